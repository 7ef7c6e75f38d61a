//! imp-compiler: resolves names, checks units and task structure, lowers to the program.
