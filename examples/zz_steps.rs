use advisor::simulate::{simulate_controlled, Controller, Options};
use advisor::Problem;
fn main() {
    for phys in ["paper", "realistic"] {
        let mut p = Problem::default();
        for (k, v) in [
            ("opening", "0.3452mm"),
            ("response_time", "4.102ms"),
            ("mass", "57kg"),
            ("initial_position", "100mm"),
            ("switch_off_position", "597.3mm"),
            ("physics", phys),
        ] {
            p.set_text(k, v).unwrap();
        }
        let t0 = std::time::Instant::now();
        let s = simulate_controlled(&p, &Options { keep_steps: true }, None, &Controller::IDEAL)
            .unwrap();
        let dt = t0.elapsed();
        let t_off = s.metrics.switch_off_time_s;
        let on = s.steps.iter().filter(|x| x.t1 <= t_off).count();
        let early = s.steps.iter().filter(|x| x.t1 <= 0.05).count();
        let brake = s
            .steps
            .iter()
            .filter(|x| x.t0 >= t_off && x.t1 <= t_off + s.metrics.braking_time_s)
            .count();
        println!("{phys}: {} steps, on-phase {on} (first 50 ms {early}), braking {brake}, after {} ; t_off {t_off:.4} braking {:.4} end {:.3}; {:?}", s.steps.len(), s.steps.len()-on-brake, s.metrics.braking_time_s, s.end_time_s, dt);
    }
}
