//! Contact benchmarks: one complete evaluation (search, Hertz, creep forces from the table) of a
//! wheelset, reported per wheelset (two wheels); creep-table generation.
//!
//! The evaluation is measured twice: in wall-clock time (criterion's default) and in the thread's CPU
//! time, which is less disturbed when other processes share the machine's cores.
//!
//! Fixed-loop mode, for instruction counts (`valgrind --tool=callgrind`, repeatable on a loaded
//! machine): `CONTACT_EVAL_LOOP=N CONTACT_EVAL_CASE=tread|flange target/release/deps/contact_eval-*`
//! builds the model and the case, runs `N` wheelset evaluations and prints a checksum of the results
//! instead of running criterion. The cost of one evaluation is the difference of two runs (`N` and 0)
//! divided by `N`.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{black_box, criterion_group, Criterion, Throughput};
use railbridge::contact::*;

/// CPU time of the calling thread, ns.
fn thread_cpu_ns() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID is supported on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

struct CpuTime;
struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "ns (cpu)"
    }
    fn scale_throughputs(&self, _typical: f64, _t: &Throughput, _values: &mut [f64]) -> &'static str {
        "ns (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = f64;
    type Value = f64;
    fn start(&self) -> f64 {
        thread_cpu_ns()
    }
    fn end(&self, i: f64) -> f64 {
        thread_cpu_ns() - i
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, v: &f64) -> f64 {
        *v
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

fn cases() -> (ContactModel, WheelsetVelocity, [RailState; 2], Vec<(&'static str, WheelsetPose)>) {
    let model = ContactModel::new(&ContactConfig::default()).unwrap();
    let vel = WheelsetVelocity { speed: 80.0, vy: 0.01, vz: -0.002, roll_rate: 0.001, yaw_rate: 0.002, spin_perturbation: 0.05 };
    let rails = [RailState { dy: 1e-4, dz: -1e-5, ..Default::default() }, RailState::default()];
    // Tread contact on both wheels (y = 3 mm) and a flange contact on the left wheel (y = 7 mm), 80 kN.
    let mut poses = Vec::new();
    for (name, y) in [("tread", 0.003), ("flange", 0.007)] {
        let eq = model.settle(y, 0.0, &vel, 80e3, CreepLaw::None).unwrap();
        let pose = WheelsetPose { yaw: 0.002, ..eq.pose };
        let c = model.evaluate(&pose, &vel, &rails).unwrap();
        assert!(c.wheels.iter().all(|w| w.q > 0.0), "both wheels in contact");
        poses.push((name, pose));
    }
    (model, vel, rails, poses)
}

fn evaluation(c: &mut Criterion) {
    let (model, vel, rails, poses) = cases();
    for (name, pose) in &poses {
        c.bench_function(&format!("contact wheelset evaluation, table, {name} (2 wheels)"), |b| {
            b.iter(|| model.evaluate(black_box(pose), black_box(&vel), black_box(&rails)).unwrap())
        });
    }
}

fn evaluation_cpu(c: &mut Criterion<CpuTime>) {
    let (model, vel, rails, poses) = cases();
    for (name, pose) in &poses {
        c.bench_function(&format!("contact wheelset evaluation cpu, table, {name} (2 wheels)"), |b| {
            b.iter(|| model.evaluate(black_box(pose), black_box(&vel), black_box(&rails)).unwrap())
        });
    }
}

/// The parts of one evaluation, per wheel (left wheel of the tread case): the geometric search, the Hertz
/// look-up and the creep-table interpolation, to see where the time goes.
fn components_cpu(c: &mut Criterion<CpuTime>) {
    let (model, vel, rails, poses) = cases();
    let pose = poses[0].1;
    let geom = model.geometry();
    let sp = geometry::SidePose { y: pose.y, z: pose.z, roll: pose.roll, yaw: pose.yaw, rail_dy: rails[0].dy, rail_dz: rails[0].dz, rail_droll: rails[0].droll };
    c.bench_function("contact part cpu: search (1 wheel)", |b| b.iter(|| geom.locate(black_box(&sp))));
    // The same wheel 10 mm higher, in flight: no candidate, so this is the scan of the gap alone.
    let sp_flight = geometry::SidePose { z: sp.z + 0.01, ..sp };
    c.bench_function("contact part cpu: scan only (1 wheel in flight)", |b| b.iter(|| geom.locate(black_box(&sp_flight))));
    let cont = model.evaluate(&pose, &vel, &rails).unwrap();
    let p = cont.wheels[0].points.iter().flatten().next().copied().unwrap();
    let table = model.creep_table();
    let cc = creep_coefficients(p.a / p.b, 0.28);
    let (xi, eta, phi) = (p.creepage[0], p.creepage[1], p.creepage[2]);
    c.bench_function("contact part cpu: creep table (1 point)", |b| {
        b.iter(|| table.forces(black_box(p.a), black_box(p.b), black_box(p.normal_force), 0.3, 82e9, cc, black_box(xi), black_box(eta), black_box(phi)))
    });
    let ht = HertzTable::new();
    c.bench_function("contact part cpu: Hertz look-up (1 point)", |b| b.iter(|| ht.coefficients(black_box(0.55), black_box(3.1), black_box(1.1e11))));
}

fn table_generation(c: &mut Criterion) {
    let mut g = c.benchmark_group("creep table");
    g.sample_size(10);
    g.bench_function("generate (FASTSIM at every node)", |b| b.iter(|| CreepTable::generate(black_box(CreepTableGrid::default()))));
    g.finish();
}

criterion_group!(benches, evaluation, table_generation);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(CpuTime);
    targets = evaluation_cpu, components_cpu
}
/// The fixed loop (see the module docs); `None` when the variable is not set.
fn fixed_loop() -> Option<()> {
    let n: usize = std::env::var("CONTACT_EVAL_LOOP").ok()?.parse().expect("CONTACT_EVAL_LOOP: a number of evaluations");
    let case = std::env::var("CONTACT_EVAL_CASE").unwrap_or_else(|_| "tread".into());
    let (model, vel, rails, poses) = cases();
    let pose = poses.iter().find(|(name, _)| *name == case).unwrap_or_else(|| panic!("CONTACT_EVAL_CASE: tread or flange, got {case}")).1;
    let mut sum = 0.0;
    for _ in 0..n {
        let c = model.evaluate(black_box(&pose), black_box(&vel), black_box(&rails)).unwrap();
        sum += c.wheels[0].q + c.wheels[1].q + c.wheels[0].force_on_wheelset[0] + c.wheels[1].moment_on_wheelset[2];
    }
    println!("{case}: {n} evaluations, checksum {sum:.17e}");
    Some(())
}

fn main() {
    if fixed_loop().is_some() {
        return;
    }
    benches();
    cpu();
    Criterion::default().configure_from_args().final_summary();
}
