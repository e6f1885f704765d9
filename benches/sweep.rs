//! Sweep benchmark: the paper's 25-point grid of Figs. 5–7 (5 masses × 5 openings, t_sp = 0,
//! pulse 10 → 210 ms) through `study::run` on rayon's default pool (all cores). Budget
//!: ≤ 50 ms wall on 2 cores.

use advisor::problem::Problem;
use advisor::study::{self, Grid, Origin, Row};
use criterion::{criterion_group, criterion_main, Criterion};

fn grid_25(c: &mut Criterion) {
    let src = include_str!("../problems/figs5-7.toml");
    let base = Problem::from_toml(src, "figs5-7.toml").expect("valid problem");
    let grid = Grid::parse(
        &base.sweep,
        &Origin::Table {
            file: "figs5-7.toml",
            table: "sweep",
        },
    )
    .expect("valid grid");
    assert_eq!(grid.len(), 25);
    eprintln!("rayon threads: {}", rayon::current_num_threads());
    c.bench_function("sweep_figs5-7_25_points", |b| {
        b.iter(|| {
            let mut rows: Vec<Row> = Vec::with_capacity(25);
            let s = study::run(std::hint::black_box(&base), &grid, &mut (), &mut rows)
                .expect("collects");
            assert_eq!(s.failed, 0);
            rows
        })
    });
}

criterion_group!(benches, grid_25);
criterion_main!(benches);
