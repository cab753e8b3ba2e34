//! Scratch timing harness (not committed): time_dyn URDF fixed|free crba|aba|rnea CALLS
use gid_rbd::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let base = a[2].parse().unwrap();
    let opts = UrdfOptions {
        base,
        locked_joints: vec![],
    };
    let m = read_urdf_file(&a[1], &opts).unwrap().model;
    let mut d = Data::new(&m);
    let mut rng = Rng::new(42);
    let st: Vec<_> = (0..64)
        .map(|_| {
            (
                random_configuration(&m, &mut rng),
                rng.vector(m.nv, -1.0, 1.0),
                rng.vector(m.nv, -1.0, 1.0),
            )
        })
        .collect();
    let n: usize = a[4].parse().unwrap();
    let mut best = f64::INFINITY;
    let mut s = 0.0;
    for _ in 0..15 {
        let t = std::time::Instant::now();
        for k in 0..n {
            let (q, v, tau) = &st[k % 64];
            match a[3].as_str() {
                "crba" => s += crba(&m, &mut d, q)[(0, 0)],
                "aba" => s += aba(&m, &mut d, q, v, tau, None)[0],
                "rnea" => s += rnea(&m, &mut d, q, v, tau)[0],
                _ => panic!(),
            }
        }
        best = best.min(t.elapsed().as_nanos() as f64 / n as f64);
    }
    println!("{} {:.0} ns/call (min of 15)  {s}", a[3], best);
}
