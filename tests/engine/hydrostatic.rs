//! Hydrostatic tank (built-in `hydrostatic-2d`: a 0.2 m water column at rest, K = 100) run to
//! its t_end of 1 s: the pressure grows linearly with depth at ρ0 |g| and the column stays at
//! rest.

use sphjet::particles::Kind;
use sphjet::Simulation;

#[test]
#[ignore = "slow tier (18 s on 2 cores): cargo test -- --ignored"]
fn pressure_gradient_and_spurious_velocity_after_settling() {
    let mut sim = Simulation::<2>::from_scene("hydrostatic-2d", &[]).expect("build hydrostatic-2d");
    let t_end = sim.scene.time.t_end;
    assert_eq!(t_end, 1.0);
    let rho0 = sim.model.eos.rho0;
    let g = sim.model.gravity.iter().map(|c| c * c).sum::<f64>().sqrt();
    let h_col = 0.2; // block max y: the free surface
    sim.run_until(t_end, Some(200_000), |_| true).expect("run");
    assert!((sim.time - t_end).abs() < 1e-12, "stopped at t = {} instead of {t_end}", sim.time);

    let p = &sim.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    // Least-squares fit p = a + b·depth over all fluid particles.
    let n = fluid.len() as f64;
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for &i in &fluid {
        let depth = h_col - p.x[i][1];
        sx += depth;
        sy += p.p[i];
        sxx += depth * depth;
        sxy += depth * p.p[i];
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let expect = rho0 * g;
    let rel = (slope - expect).abs() / expect;
    let vmax = sim.diagnostics().max_speed;
    let vscale = (g * h_col).sqrt();
    eprintln!(
        "hydrostatic-2d at t = {:.3} s after {} steps: dp/d(depth) = {slope:.2} Pa/m (ρ0|g| = {expect:.2}, {:.3} % off), max speed {vmax:.3e} m/s ({:.3} % of sqrt(gH))",
        sim.time,
        sim.n_steps,
        100.0 * rel,
        100.0 * vmax / vscale
    );
    // 2 %: with K = 100 the exact Tait hydrostatics differ from ρ0 g (H − y) by ≈ 0.2 %
    // (physics.md §2) and SPH's free-surface pressure deficit in the top 2h skews the fit by
    // about 1 %; a wrong gravity, EOS constant or wall pressure would be off by much more.
    assert!(rel < 0.02, "pressure slope {slope} Pa/m vs ρ0|g| = {expect} ({:.2} % off)", 100.0 * rel);
    // 1 % of sqrt(g H): the column must have settled; a leaking wall or an unbalanced
    // pressure term drives currents of order sqrt(g H) itself.
    assert!(vmax < 0.01 * vscale, "max fluid speed {vmax} m/s, bound {}", 0.01 * vscale);
    // Nothing left the tank.
    for &i in &fluid {
        let x = p.x[i];
        assert!(x[0] > 0.0 && x[0] < 0.2 && x[1] > 0.0 && x[1] < 0.21, "fluid particle at {x:?}");
    }
}
