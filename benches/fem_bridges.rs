//! Structural step and factorisation on the bridges of the study, for both sparse direct solvers.
//!
//! Reports (printed once, then measured by criterion): DOF count and half-bandwidth of each bridge,
//! the factorisation time of the effective matrix, and the time of one communication step with 16
//! moving wheelsets (Newmark, one sub-step, h = 2 ms).

use criterion::{criterion_group, criterion_main, Criterion};
use railbridge::interface::{GroundAcceleration, Side, WheelsetLoad};
use railbridge::fem::newmark::HhtParameters;
use railbridge::fem::solver::{SolverKind, SpdFactor};
use railbridge::fem::sparse::CsrMatrix;
use railbridge::structure::{BridgeDefinition, FeBridge, SolveOptions, StructuralModel};
use std::hint::black_box;

/// The shipped resources folder of the source tree.
fn source_resources() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn train(t: f64) -> Vec<WheelsetLoad> {
    let v = 300.0 / 3.6;
    (0..16)
        .map(|i| {
            let car = (i / 4) as f64;
            let offs = [0.0, 2.5, 17.5, 20.0][i % 4];
            let mut l = WheelsetLoad {
                x: 30.0 + v * t - car * 25.0 - offs,
                ..Default::default()
            };
            for s in Side::BOTH {
                l.rails[s.index()].fz = -70e3;
                l.rails[s.index()].fy = 2e3;
            }
            l
        })
        .collect()
}

fn effective(b: &FeBridge, h: f64) -> CsrMatrix {
    let p = HhtParameters::hht(0.0);
    let sys = b.system();
    let kc = CsrMatrix::linear_combination(p.gamma * h, &sys.c, p.beta * h * h, &sys.k);
    CsrMatrix::linear_combination(1.0, &sys.m, 1.0, &kc)
}

fn bench(c: &mut Criterion) {
    let res = source_resources();
    for name in ["alverca", "volga"] {
        let def = BridgeDefinition::from_path(&res.join(format!("bridges/{name}.toml"))).unwrap();
        for solver in [SolverKind::Band, SolverKind::Sparse] {
            let opts = SolveOptions {
                solver,
                ..Default::default()
            };
            let mut b = FeBridge::new(&def, 16, opts).unwrap();
            let eff = effective(&b, 2e-3);
            println!(
                "{name}: {} DOFs, {} stored entries, half-bandwidth {} (RCM); solver {solver:?}",
                b.dof_count(),
                eff.nnz(),
                eff.half_bandwidth()
            );
            let mut g = c.benchmark_group(format!("{name}/{solver:?}"));
            g.sample_size(10);
            g.bench_function("factorise effective matrix", |bch| {
                bch.iter(|| black_box(SpdFactor::factor(solver, &eff).unwrap()))
            });
            b.set_current_inputs(&train(0.0), GroundAcceleration::default());
            let h = 2e-3;
            let mut t = 0.0;
            b.step(h, &train(h), GroundAcceleration::default()).unwrap();
            t += h;
            g.bench_function("step, 16 wheelsets", |bch| {
                bch.iter(|| {
                    t += h;
                    b.step(h, &train(t), GroundAcceleration { ay: 0.3, az: 0.0 })
                        .unwrap();
                })
            });
            g.finish();
        }
    }
}

/// The same step in modal coordinates (alverca, 100 modes; its error is in tests/structure_modal.rs).
fn bench_modal(c: &mut Criterion) {
    let res = source_resources();
    let def = BridgeDefinition::from_path(&res.join("bridges/alverca.toml")).unwrap();
    let opts = SolveOptions {
        modal_modes: Some(100),
        ..Default::default()
    };
    let mut b = FeBridge::new(&def, 16, opts).unwrap();
    b.set_current_inputs(&train(0.0), GroundAcceleration::default());
    let h = 2e-3;
    let mut t = 0.0;
    let mut g = c.benchmark_group("alverca/modal100");
    g.sample_size(10);
    g.bench_function("step, 16 wheelsets", |bch| {
        bch.iter(|| {
            t += h;
            b.step(h, &train(t), GroundAcceleration { ay: 0.3, az: 0.0 })
                .unwrap();
        })
    });
    g.finish();
}

/// One solve with the factorised effective matrix (1 ms step, as the co-simulation), by the
/// project's compact simplicial factor and by faer's own solver on the same factorisation, and the
/// interleaved solve of 16 right-hand sides (the influence columns).
fn bench_solve(c: &mut Criterion) {
    let res = source_resources();
    let def = BridgeDefinition::from_path(&res.join("bridges/alverca.toml")).unwrap();
    let b = FeBridge::new(&def, 16, SolveOptions::default()).unwrap();
    let eff = effective(&b, 1e-3);
    let n = eff.order();
    let rhs: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
    let ours = railbridge::fem::simplicial::SimplicialLlt::factor(&eff).unwrap().unwrap();
    let mut trip = Vec::new();
    for i in 0..n {
        for (j, v) in eff.row(i) {
            if j <= i {
                trip.push(faer::sparse::Triplet::new(i, j, v));
            }
        }
    }
    let mat = faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
    let theirs = mat.sp_cholesky(faer::Side::Lower).unwrap();
    println!("alverca effective matrix: {n} equations, {} entries in L", ours.factor_nnz());
    let mut g = c.benchmark_group("alverca/solve");
    g.sample_size(50);
    let mut x = rhs.clone();
    g.bench_function("compact simplicial, one right-hand side", |bch| {
        bch.iter(|| {
            x.copy_from_slice(&rhs);
            ours.solve_in_place(black_box(&mut x));
        })
    });
    g.bench_function("faer, one right-hand side", |bch| {
        bch.iter(|| {
            x.copy_from_slice(&rhs);
            faer::linalg::solvers::Solve::solve_in_place(&theirs, faer::MatMut::from_column_major_slice_mut(black_box(&mut x), n, 1));
        })
    });
    let many: Vec<f64> = (0..16 * n).map(|i| (0.37 * i as f64).sin()).collect();
    let mut xm = many.clone();
    g.bench_function("compact simplicial, 16 right-hand sides", |bch| {
        bch.iter(|| {
            xm.copy_from_slice(&many);
            ours.solve_many_in_place(black_box(&mut xm), 16);
        })
    });
    g.bench_function("faer, 16 right-hand sides", |bch| {
        bch.iter(|| {
            xm.copy_from_slice(&many);
            faer::linalg::solvers::Solve::solve_in_place(&theirs, faer::MatMut::from_column_major_slice_mut(black_box(&mut xm), n, 16));
        })
    });
    g.finish();
}

criterion_group!(benches, bench, bench_modal, bench_solve);
criterion_main!(benches);
