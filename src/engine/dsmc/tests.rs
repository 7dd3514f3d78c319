//! DSMC physics against kinetic theory (fast cases; the long ones are integration tests).

use super::*;
use crate::engine::Snapshot;

/// Snapshot taus, temperatures and a2.
#[derive(Default)]
struct Series(Vec<(f64, f64, f64, f64, u64)>);

impl Observer for Series {
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        self.0
            .push((s.tau, s.temperature(), s.a2(), s.time, s.collisions));
        Control::Continue
    }
}

fn params(n: usize, alpha: f64, model: Model, box_mfp: f64) -> DsmcParams {
    let density = 0.05;
    DsmcParams {
        density,
        box_side: box_mfp * crate::theory::lambda_h(density),
        restitution: alpha,
        warmup_tau: 2.0,
        tau_max: 50.0,
        snapshot_every: 1.0,
        seed: 11,
        knobs: DsmcKnobs {
            particles: n,
            cell_size: 0.5,
            dt: 0.1,
            model,
        },
    }
}

#[test]
fn elastic_rate_is_boltzmanns() {
    let mut p = params(20000, 1.0, Model::Homogeneous, 10.0);
    p.tau_max = 20.0;
    let mut s = Series::default();
    let r = Dsmc::new(p).run(&mut s);
    let (t0, t1) = (s.0[0], s.0[s.0.len() - 1]);
    let rate = 2.0 * (t1.4 - t0.4) as f64 / (20000.0 * (t1.3 - t0.3));
    let theory = 2.0 * p.density * std::f64::consts::PI.sqrt();
    eprintln!(
        "rate/theory {} T {} a2 {}",
        rate / theory,
        r.temperature,
        t1.2
    );
    assert!((rate / theory - 1.0).abs() < 0.005);
}
