//! The objectives against the simulations they wrap.

use tune::TuneSpec;

fn load(name: &str) -> TuneSpec {
    let path = format!("{}/../../configs/tune/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The controller objective at the reference gains equals ITAE + 0.002·ISU of the same
/// scenario simulated directly.
#[test]
fn controller_objective_is_the_weighted_closed_loop_figures() {
    let spec = load("iadrc_pmdc.json");
    let job = spec.validate().unwrap();
    let a = job.assess(&job.reference);
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &spec.objective else {
        panic!("a controller objective")
    };
    let m = scenario.validate().unwrap().evaluate(0).unwrap();
    let expected = m.itae + 0.002 * m.isu;
    assert!(
        (a.cost.unwrap() - expected).abs() <= 1e-12 * expected,
        "{:?} vs {expected}",
        a.cost
    );
    assert_eq!(a.parameters["controller.law.k11"], 144.2110);
    assert_eq!(a.converged, Some(true));
}

/// The robust variant's plants are seeded: the same seed gives the same cost, another
/// seed another, and the worst case is never below the nominal cost.
#[test]
fn robust_variant_is_seeded_and_worst_case() {
    let spec = load("iadrc_pmdc_robust.json");
    let job = spec.validate().unwrap();
    let c1 = job.assess(&job.reference).cost.unwrap();
    let again = spec
        .validate()
        .unwrap()
        .assess(&job.reference)
        .cost
        .unwrap();
    assert_eq!(c1, again);
    let mut other = spec.clone();
    if let tune::spec::ObjectiveSpec::Controller {
        robust: Some(r), ..
    } = &mut other.objective
    {
        r.seed += 1;
    }
    let c2 = other
        .validate()
        .unwrap()
        .assess(&job.reference)
        .cost
        .unwrap();
    assert_ne!(c1, c2);
    let nominal = load("iadrc_pmdc.json").validate().unwrap();
    let cn = nominal.assess(&nominal.reference).cost.unwrap();
    assert!(c1 >= cn && c2 >= cn, "{c1} {c2} {cn}");
}

#[test]
fn controller_config_errors_name_the_field() {
    let mut spec = load("iadrc_pmdc.json");
    spec.free[0].name = "controller.law.kappa".into();
    spec.free[1].lower = -5.0;
    if let tune::spec::ObjectiveSpec::Controller { robust, .. } = &mut spec.objective {
        *robust = Some(
            serde_json::from_str(r#"{"variations": {"jeq": 1.5, "inertia": 0.1}, "samples": 0}"#)
                .unwrap(),
        );
    }
    let e = spec.validate().err().unwrap().to_string();
    for needle in [
        "free[0].name",
        "not a parameter of the controller scenario",
        "free[1].lower",
        "objective.robust.samples",
        "objective.robust.variations.jeq",
        "objective.robust.variations.inertia",
    ] {
        assert!(e.contains(needle), "`{needle}` missing from {e}");
    }
}

/// The differentiator objective's batch path gives exactly the costs of the one-by-one
/// path, for valid, invalid and unresolved candidates alike.
#[test]
fn batch_costs_equal_scalar_costs() {
    use tune::Objective;
    let mut spec = load("sond_paper_case1.json");
    // refuse the candidates the paper's step resolves worst (Table I has h·ωn = 2.24)
    if let tune::spec::ObjectiveSpec::Differentiator { max_step_wn, .. } = &mut spec.objective {
        *max_step_wn = Some(2.5);
    }
    let job = spec.validate().unwrap();
    let mut xs: Vec<Vec<f64>> = Vec::new();
    for i in 0..21 {
        let f = 1.0 + 0.15 * (i as f64 - 10.0);
        xs.push(vec![
            128.0 * f.abs().max(0.05),
            0.0376 / f.abs().max(0.05),
            19.0 * f.abs().max(0.05),
        ]);
    }
    xs.push(vec![-1.0, 0.03, 19.0]); // b < 0: invalid
    let refs: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
    let batch = job.objective.cost_many(&refs);
    let one_by_one: Vec<f64> = xs.iter().map(|x| job.objective.cost(x)).collect();
    assert_eq!(batch.len(), one_by_one.len());
    for (i, (a, b)) in batch.iter().zip(&one_by_one).enumerate() {
        assert!(a == b || (a.is_nan() && b.is_nan()), "{i}: {a} vs {b}");
    }
    assert!(
        batch.iter().any(|c| c.is_nan()),
        "some candidates are refused"
    );
    assert!(batch.iter().filter(|c| c.is_finite()).count() > 10);
}

/// The controller objective's batch path (the candidates of each plant in lockstep) gives
/// exactly `cost` and `evaluate`'s costs, on the robust variant's five plants, for valid,
/// invalid (δ < 0) and badly resolved candidates alike (a diverging one is
/// `sim`'s `control_batch` tests').
#[test]
fn controller_batch_costs_equal_scalar_costs() {
    use tune::Objective;
    let spec = load("iadrc_pmdc_robust.json");
    let job = spec.validate().unwrap();
    let r = &job.reference;
    let mut xs: Vec<Vec<f64>> = (0..6)
        .map(|i| {
            let f = 1.0 + 0.1 * (i as f64 - 2.0);
            vec![r[0] * f, r[1] / f, r[2] * f, r[3] * f.sqrt(), r[4] * f]
        })
        .collect();
    xs.push(vec![r[0], r[1], r[2], r[3], -1.0]); // δ < 0: invalid
    xs.push(vec![5000.0, r[1], r[2], r[3], r[4]]); // ρ·h = 5: beyond RK4's stability, a large cost
    let refs: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
    let batch = job.objective.cost_many(&refs);
    for (i, x) in xs.iter().enumerate() {
        let (a, b) = (job.objective.cost(x), job.objective.evaluate(x).cost);
        let c = batch[i];
        let same = |p: f64, q: f64| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan());
        assert!(
            same(a, c) && same(b, c),
            "{i}: cost {a}, evaluate {b}, cost_many {c}"
        );
    }
    assert!(batch[6].is_nan(), "{batch:?}");
    assert!(batch[..6].iter().all(|c| c.is_finite()), "{batch:?}");
    assert!(batch[7] > 10.0 * batch[0], "{batch:?}");
}

/// A candidate's scenario set on the held, validated loop (`ControllerObjective::scenario`)
/// is the one its config gives (`scenario_from_config`: the document edited and validated
/// again), on every plant of the robust variant, for free parameters in each block and in
/// the controller itself (b0, u_max): equal scenarios where the config accepts the
/// candidate, refused where it refuses it (with the same message where the numbers are
/// finite: JSON cannot hold the others).
#[test]
fn candidates_on_the_held_loop_are_the_configs() {
    let mut spec = load("iadrc_pmdc_robust.json");
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &mut spec.objective else {
        panic!("a controller objective")
    };
    scenario.controller.b0 = Some(1.7);
    scenario.controller.u_max = Some(40.0);
    let mut extra: Vec<tune::FreeParam> = serde_json::from_value(serde_json::json!([
        { "name": "controller.observer.beta2", "lower": 100.0, "upper": 5000.0 },
        { "name": "controller.observer.alpha", "lower": 0.1, "upper": 0.99 },
        { "name": "controller.b0", "lower": 0.5, "upper": 5.0 },
        { "name": "controller.u_max", "lower": 1.0, "upper": 100.0 }
    ]))
    .unwrap();
    spec.free.append(&mut extra);
    let job = spec.validate().unwrap();
    let tune::job::JobObjective::Controller(o) = &job.objective else {
        panic!("a controller objective")
    };
    let r = job.reference.clone();
    assert_eq!(r.len(), 9);
    let with = |i: usize, v: f64| {
        let mut x = r.clone();
        x[i] = v;
        x
    };
    let mut xs = vec![r.clone()];
    for (i, f) in [(0, 1.3), (2, 0.7), (5, 1.1), (6, 0.9), (7, 1.2), (8, 0.5)] {
        xs.push(with(i, r[i] * f));
    }
    let refused = [
        with(4, -1.0),          // δ < 0
        with(6, 1.5),           // SMESO's α outside (0, 1)
        with(7, 0.0),           // b0 = 0
        with(8, -3.0),          // u_max < 0
        with(1, f64::NAN),      // not a number
        with(3, f64::INFINITY), // not finite
    ];
    xs.extend(refused.iter().cloned());
    let (mut accepted, mut rejected) = (0, 0);
    for (i, x) in xs.iter().enumerate() {
        for plant in 0..o.plants() {
            let held = o.scenario(x, plant);
            let config = o.scenario_from_config(x, plant);
            match (&held, &config) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b, "candidate {i}, plant {plant}");
                    accepted += 1;
                }
                (Err(a), Err(b)) => {
                    if x.iter().all(|v| v.is_finite()) {
                        assert_eq!(a, b, "candidate {i}, plant {plant}");
                    }
                    rejected += 1;
                }
                _ => panic!("candidate {i}, plant {plant}: {held:?} vs {config:?}"),
            }
        }
    }
    assert_eq!((accepted, rejected), (7 * 5, 6 * 5));
}

/// Over several noise seeds the cost is the mean (or the worst) of the single-seed costs.
#[test]
fn noise_seeds_average_or_take_the_worst() {
    use tune::Objective;
    let spec = load("sond_noise_spectrum.json");
    let job = spec.validate().unwrap();
    let x = job.reference.clone();
    let single = |seed: u64| {
        let mut s = spec.clone();
        if let tune::spec::ObjectiveSpec::Differentiator { noise_seeds, .. } = &mut s.objective {
            *noise_seeds = vec![seed];
        }
        s.validate().unwrap().objective.cost(&x)
    };
    let costs: Vec<f64> = [1, 2, 3, 4].into_iter().map(single).collect();
    assert!(
        costs.windows(2).any(|w| w[0] != w[1]),
        "seeds give different noise"
    );
    let mean = costs.iter().sum::<f64>() / 4.0;
    let got = job.objective.cost(&x);
    assert!((got - mean).abs() <= 1e-12 * mean, "{got} vs {mean}");
    let mut worst = spec.clone();
    if let tune::spec::ObjectiveSpec::Differentiator { aggregate, .. } = &mut worst.objective {
        *aggregate = tune::objectives::controller::Aggregate::Worst;
    }
    let w = worst.validate().unwrap().objective.cost(&x);
    assert_eq!(w, costs.iter().copied().fold(f64::MIN, f64::max));
    // and the batch path agrees with the one-by-one path over the seeds
    let refs: Vec<&[f64]> = vec![&x, &x];
    assert_eq!(job.objective.cost_many(&refs), vec![got, got]);
}

/// A controller tune on the batch path gives the same run on 1, 2 and 3 threads: the pool
/// cuts the swarm into different chunks (so the candidates meet different lane widths and
/// paddings), and each candidate's cost does not depend on it. The robust variant's
/// five plants, 2 s of the scenario, a 10-particle swarm for 3 iterations and a short
/// polish.
#[test]
fn a_controller_tune_is_the_same_on_any_thread_count() {
    struct Keep(Vec<(u64, f64, Vec<f64>)>);
    impl tune::Monitor for Keep {
        fn iteration(&mut self, r: &tune::LogRecord) -> tune::Flow {
            self.0
                .push((r.evaluations, r.best_cost, r.best_parameters.clone()));
            tune::Flow::Continue
        }
        fn checkpoint(&mut self, _: &tune::Checkpoint) -> Result<(), String> {
            Ok(())
        }
    }
    let mut spec = load("iadrc_pmdc_robust.json");
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &mut spec.objective else {
        panic!("a controller objective")
    };
    scenario.horizon = 2.0;
    scenario.torque = serde_json::from_value(
        serde_json::json!({ "kind": "step", "time": 1.0, "torque": 2.0, "rise_time": 0.0 }),
    )
    .unwrap();
    spec.solver = serde_json::from_value(serde_json::json!({
        "kind": "pso_nm",
        "pso": { "particles": 10, "iterations": 3 },
        "polish": { "iterations": 6, "initial_step": 0.05, "sd_tolerance": 1e-12 }
    }))
    .unwrap();
    spec.checkpoint_every = 0;
    let job = spec.validate().unwrap();
    let runs: Vec<_> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut log = Keep(Vec::new());
            let out = job.run().start(&pool, &mut log).unwrap();
            (out.best, out.best_cost.to_bits(), out.evaluations, log.0)
        })
        .collect();
    assert!(runs[0].2 >= 40, "{} evaluations", runs[0].2);
    assert!(f64::from_bits(runs[0].1).is_finite());
    assert_eq!(runs[0], runs[1], "1 vs 2 threads");
    assert_eq!(runs[0], runs[2], "1 vs 3 threads");
}
