//! The baseline every compiler benchmark measures beside its own figures, in
//! the same run: 1000 dependent `f64` adds (as in the runtime's benchmarks),
//! so that a reader on another machine, or on this one under another load,
//! compares ratios. Included by `compile.rs` and `frontend.rs` with `#[path]`;
//! divan lists it as `baseline::add_chain_1000`.

use divan::Bencher;

/// 1000 dependent `f64` adds: 1000 × the add latency, whatever the input.
#[divan::bench(sample_count = 20)]
fn add_chain_1000(bencher: Bencher) {
    bencher.bench_local(|| {
        let mut sum = divan::black_box(0.0f64);
        let step = divan::black_box(1.0e-3);
        for _ in 0..1000 {
            sum += step;
        }
        divan::black_box(sum)
    });
}
