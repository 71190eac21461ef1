//! A differentiator cost evaluation allocates nothing per step, on the scalar and on the
//! batch path (counted by a global allocator, per thread).

use sim::metrics::MetricWindow;
use sim::noise::Noise;
use sim::signal::Signal;
use sim::{InputGrid, Method, Scheme, Sond, SondParams};

use crate::alloc_count::allocations;

#[test]
fn evaluations_allocate_nothing_per_step() {
    let signal = Signal::Sine {
        amplitude: 1.0,
        frequency: 1.0,
        phase: 0.0,
    };
    let noise = [Noise::Tone {
        amplitude: 0.001,
        frequency: 10.0,
        phase: 0.0,
    }];
    let window = MetricWindow {
        start: 0.0,
        end: 2.0,
        settle_time: 0.5,
        arrival_band: 0.05,
    };
    let sond = Sond::new(SondParams::PAPER).unwrap();
    let method = Method::Sond(sond);
    let sonds = vec![sond; 16];
    for steps in [1000, 8000] {
        // the input buffer is built once per scenario, outside the evaluations
        let grid = InputGrid::sample(
            &signal,
            &sim::measurement::Measurement::new(&noise, 1, 2.0, None),
            Scheme::Rk4,
            2.0 / steps as f64,
            steps,
        );
        let scalar = allocations(|| {
            method.evaluate(&grid, window).unwrap();
        });
        assert_eq!(scalar, 0, "{steps} steps: the scalar path allocated");
        // the batch path allocates its result vector only, whatever the number of steps
        let batch = allocations(|| {
            sim::batch::sond_batch(&sonds, &grid, window);
        });
        assert_eq!(
            batch, 1,
            "{steps} steps: the batch path allocated {batch} times"
        );
    }
}
