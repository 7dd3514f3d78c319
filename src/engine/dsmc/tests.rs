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

/// Every bit a run reports: collision records, snapshots, the report, the momentum.
struct Bits(xxhash_rust::xxh3::Xxh3);

impl Observer for Bits {
    fn on_collision(&mut self, c: &crate::engine::CollisionRecord) {
        let v = [
            c.ci.x,
            c.ci.y,
            c.cj.x,
            c.cj.y,
            c.v0,
            c.sigma_hat.x,
            c.sigma_hat.y,
            c.time,
            c.tau,
            c.restitution,
        ];
        for x in v {
            self.0.update(&x.to_le_bytes());
        }
        self.0.update(&c.i.to_le_bytes());
        self.0.update(&c.j.to_le_bytes());
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        let head = [s.tau, s.time, s.velocity_scale, s.energy_scale, s.box_side];
        for x in head {
            self.0.update(&x.to_le_bytes());
        }
        self.0.update(&s.index.to_le_bytes());
        self.0.update(&s.collisions.to_le_bytes());
        for (p, v) in s.pos.iter().zip(s.vel) {
            for x in [p.x, p.y, v.x, v.y] {
                self.0.update(&x.to_le_bytes());
            }
        }
        Control::Continue
    }
}

/// The xxh3 of everything run `d` reports (2D).
fn bits(mut d: Dsmc) -> u64 {
    let mut b = Bits(xxhash_rust::xxh3::Xxh3::new());
    let r = d.run(&mut b);
    b.0.update(format!("{r:?}").as_bytes());
    let m = d.momentum();
    b.0.update(&m.x.to_le_bytes());
    b.0.update(&m.y.to_le_bytes());
    b.0.digest()
}

#[test]
fn two_d_output_is_pinned() {
    let mut homog = params(3000, 0.9, Model::Homogeneous, 10.0);
    homog.tau_max = 10.0;
    let mut spatial = params(6000, 0.9, Model::Spatial, 30.0);
    spatial.tau_max = 10.0;
    let mut guarded = params(3000, 0.8, Model::Spatial, 40.0);
    guarded.knobs.dt = 1.5;
    guarded.knobs.cell_size = 3.0;
    guarded.tau_max = 8.0;
    let mut auto = params(4000, 0.9, Model::Auto, 30.0);
    auto.tau_max = 6.0;
    let vel: Vec<DVec2> = (0..2000)
        .map(|k| DVec2::new((k % 7) as f64 - 3.0, (k % 5) as f64 - 2.0))
        .collect();
    let got = [
        bits(Dsmc::new(homog)),
        bits(Dsmc::new(spatial)),
        bits(Dsmc::new(guarded)),
        bits(Dsmc::new(auto)),
        bits(Dsmc::with_velocities(homog, &vel)),
    ];
    // Computed by the 2D-only engine before it was made generic over the dimension
    // (commit d4ad5e6): the generic code must do the same float operations in the same
    // order, and draw the same random numbers.
    let want = [
        0x2aaf_89ca_b4fb_52b3,
        0xa01a_ca04_5603_59c5,
        0x6f9a_1639_b149_7f48,
        0x75cf_2958_b8f8_4678,
        0x1a2b_3590_edce_d675,
    ];
    assert_eq!(got, want, "{got:x?}");
}
