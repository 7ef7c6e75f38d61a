//! Robot models: serial chains of revolute and prismatic joints, kinematics and dynamics.
