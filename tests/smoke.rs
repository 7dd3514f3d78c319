use gran_node::engine::md::{Md, MdKnobs, MdParams};
use gran_node::engine::{Control, Observer, Snapshot};

struct Probe { t: Vec<(f64, f64, f64, f64)> }
impl Observer for Probe {
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        self.t.push((s.tau, s.time, s.temperature(), s.a2()));
        Control::Continue
    }
    fn wants_collisions(&self) -> bool { false }
}

#[test]
fn smoke() {
    for alpha in [std::env::var("ALPHA").map(|a| a.parse().unwrap()).unwrap_or(1.0)] {
        let p = MdParams { particles: 16000, box_side: 565.685424949238, restitution: alpha, warmup_tau: 10.0,
            tau_max: if alpha < 1.0 { 200.0 } else { 20.0 }, snapshot_every: 10.0, seed: 1, knobs: MdKnobs { cell_size: std::env::var("CELL").ok().map(|c| c.parse().unwrap()), ..MdKnobs::default() } };
        let t0 = std::time::Instant::now();
        let mut md = Md::new(p).unwrap();
        let mut pr = Probe { t: vec![] };
        let r = md.run(&mut pr);
        let el = t0.elapsed().as_secs_f64();
        for x in &pr.t { eprintln!("{:?}", x); }
        eprintln!("{:?}\n{:.0} coll/s cells {}", r, r.events.collisions as f64 / el, md.cells_per_side());
    }
}
