use lunarlab_env::{BaselinePolicy, LunarLander, LunarLanderConfig};
use std::time::Instant;
fn main() {
    let t = Instant::now();
    std::thread::scope(|s| {
        for k in 0..2 {
            s.spawn(move || {
                let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
                let mut p = BaselinePolicy::by_name("random", k).unwrap();
                let mut obs = env.reset(Some(k));
                for _ in 0..200_000 {
                    let st = env.step(p.act(&obs, false)).unwrap();
                    obs = if st.done() { env.reset(None) } else { st.obs };
                }
            });
        }
    });
    println!("{:.0} steps/s total", 400_000.0 / t.elapsed().as_secs_f64());
}
