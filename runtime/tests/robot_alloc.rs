//! No robot algorithm allocates once its workspace exists: a counting global allocator proves it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use imp_runtime::robot::{
    self, Chain, PlanarLink, Workspace, coriolis, forward_dynamics, forward_kinematics,
    friction_torque, gravity_torque, gyration, inverse_dynamics, jacobian, jdot_qd, kinetic_energy,
    mass_matrix, mobility, orientation, potential_energy, solve_mass_matrix,
};
use nalgebra::Vector3;

/// Counts the allocations made by the current thread, so the test harness's own threads
/// do not disturb the count.
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Runs every algorithm at a sequence of states and returns the allocations made.
fn allocations_per_sweep(chain: &Chain, ws: &mut Workspace) -> usize {
    let n = chain.n_joints();
    // Fixed-size stack buffers: nothing here allocates.
    let mut q = [0.0; 16];
    let mut qd = [0.0; 16];
    let mut values = [0.0; 16];
    let before = allocations();
    for step in 0..50 {
        for i in 0..n {
            let t = step as f64 * 0.013 + i as f64 * 0.7;
            q[i] = t.sin();
            qd[i] = (1.3 * t).cos();
            values[i] = 0.1 * t;
        }
        let (q, qd) = (&q[..n], &qd[..n]);
        forward_kinematics(chain, ws, q).unwrap();
        jacobian(chain, ws, q).unwrap();
        jdot_qd(chain, ws, q, qd).unwrap();
        mass_matrix(chain, ws, q).unwrap();
        coriolis(chain, ws, q, qd).unwrap();
        gravity_torque(chain, ws, q).unwrap();
        friction_torque(chain, ws, qd).unwrap();
        inverse_dynamics(chain, ws, q, qd, &values[..n]).unwrap();
        forward_dynamics(chain, ws, q, qd, &values[..n]).unwrap();
        mobility(chain, ws, q).unwrap();
        gyration(chain, ws, q).unwrap();
        solve_mass_matrix(chain, ws, q, &mut values[..n]).unwrap();
        kinetic_energy(chain, ws, q, qd).unwrap();
        potential_energy(chain, ws, q).unwrap();
        orientation(chain, ws, q).unwrap();
        ws.tip_orientation();
        ws.angular_jdot_qd();
        // The per-tick bundle, from a cold cache.
        ws.invalidate();
        robot::tick(chain, ws, q, qd).unwrap();
    }
    allocations() - before
}

#[test]
fn no_algorithm_allocates_after_the_workspace_is_built() {
    let panda = Chain::from_urdf_str(
        include_str!("../../examples/robots/panda.urdf"),
        "panda_hand_tcp",
        None,
    )
    .unwrap();
    let planar = Chain::planar(
        &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
        Vector3::new(0.0, -9.81, 0.0),
    )
    .unwrap();
    let spherical = Chain::from_urdf_str(
        include_str!("../../examples/robots/spherical.urdf"),
        "tip",
        None,
    )
    .unwrap();
    for chain in [panda, planar, spherical] {
        let mut ws = Workspace::new(&chain);
        // The counter sees allocations: building a workspace does allocate.
        let before = allocations();
        let _other = Workspace::new(&chain);
        assert!(
            allocations() > before,
            "the counting allocator is not counting"
        );
        assert_eq!(allocations_per_sweep(&chain, &mut ws), 0);
    }
}
