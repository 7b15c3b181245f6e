//! Suspension throughput and accuracy: Rocky 7 (disc contact) settled at random poses on random
//! terrains of the roughness family ([`crate::sweep::rough_terrain`]), cold (no seed) and warm
//! (seeded by the configuration settled 2 cm behind along the heading).

use std::time::Instant;

use roughtraj_suspension::{PlanarPose, SettleError};

use crate::setup::{ExperimentError, rocky7_settler};
use crate::stats::Quantiles;
use crate::sweep::rough_terrain;
use roughtraj_testkit::SeededRng;

/// Settles on one terrain.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SettleBatch {
    /// Roughness ρ, m.
    pub roughness_m: f64,
    /// Poses tried.
    pub poses: usize,
    /// Cold settles that succeeded.
    pub cold_ok: usize,
    /// Warm settles that succeeded (of the poses whose seed settled).
    pub warm_ok: usize,
    /// Warm settles attempted (poses whose seed settled).
    pub warm_tried: usize,
    /// Wall time of all cold settles, s.
    pub cold_time_s: f64,
    /// Wall time of all warm settles, s.
    pub warm_time_s: f64,
    /// Max |residual| of each successful cold settle, m.
    pub cold_residuals_m: Vec<f64>,
    /// Max |residual| of each successful warm settle, m.
    pub warm_residuals_m: Vec<f64>,
    /// Newton iterations of each successful cold settle.
    pub cold_iterations: Vec<f64>,
    /// Newton iterations of each successful warm settle.
    pub warm_iterations: Vec<f64>,
    /// Failure kinds (cold) with counts.
    pub failures: Vec<(String, usize)>,
}

fn kind(e: &SettleError) -> String {
    let s = format!("{e:?}");
    s.split(|c: char| !c.is_alphanumeric())
        .next()
        .unwrap_or("")
        .to_string()
}

/// Settles `poses` random poses (x ∈ [0, 9] m, y ∈ [−4, 4] m, any yaw) on terrain `index` of
/// roughness `rho_m`.
pub fn batch(seed: u64, rho_m: f64, index: u64, poses: usize) -> SettleBatch {
    let mut out = SettleBatch {
        roughness_m: rho_m,
        poses,
        ..SettleBatch::default()
    };
    let mut rng = SeededRng::stream(seed ^ 0x5E77_1E00, index);
    let Ok(terrain) = rough_terrain(&mut rng, rho_m) else {
        out.failures.push(("terrain".into(), poses));
        return out;
    };
    let pose_list: Vec<PlanarPose> = (0..poses)
        .map(|_| PlanarPose {
            x: rng.uniform(0.0, 9.0),
            y: rng.uniform(-4.0, 4.0),
            yaw: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        })
        .collect();
    let mut settler = rocky7_settler();
    let seeds: Vec<_> = pose_list
        .iter()
        .map(|p| {
            let behind = PlanarPose {
                x: p.x - 0.02 * p.yaw.cos(),
                y: p.y - 0.02 * p.yaw.sin(),
                yaw: p.yaw,
            };
            settler.settle(&terrain, behind, None, &[]).ok()
        })
        .collect();
    let mut cold = Vec::with_capacity(poses);
    let t0 = Instant::now();
    for p in &pose_list {
        cold.push(settler.settle(&terrain, *p, None, &[]));
    }
    out.cold_time_s = t0.elapsed().as_secs_f64();
    let mut warm = Vec::with_capacity(poses);
    let t0 = Instant::now();
    for (p, s) in pose_list.iter().zip(&seeds) {
        if let Some(s) = s {
            warm.push(settler.settle(&terrain, *p, Some(s), &[]));
        }
    }
    out.warm_time_s = t0.elapsed().as_secs_f64();
    out.warm_tried = warm.len();
    for r in &cold {
        match r {
            Ok(c) => {
                out.cold_ok += 1;
                out.cold_residuals_m.push(c.max_residual);
                out.cold_iterations.push(c.iterations as f64);
            }
            Err(e) => {
                let k = kind(e);
                match out.failures.iter_mut().find(|(n, _)| *n == k) {
                    Some((_, n)) => *n += 1,
                    None => out.failures.push((k, 1)),
                }
            }
        }
    }
    for c in warm.iter().flatten() {
        out.warm_ok += 1;
        out.warm_residuals_m.push(c.max_residual);
        out.warm_iterations.push(c.iterations as f64);
    }
    out
}

/// Statistics of one roughness level.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SettleSummary {
    /// Roughness ρ, m.
    pub roughness_m: f64,
    /// Terrains.
    pub terrains: usize,
    /// Poses (cold settles attempted).
    pub poses: usize,
    /// Successful cold settles.
    pub cold_ok: usize,
    /// Warm settles attempted / successful.
    pub warm_tried: usize,
    /// Successful warm settles.
    pub warm_ok: usize,
    /// Cold settles per second per core (all attempts / their total time).
    pub cold_per_s: f64,
    /// Warm settles per second per core.
    pub warm_per_s: f64,
    /// Max |contact residual| of successful cold settles, m.
    pub cold_residual_m: Option<Quantiles>,
    /// Max |contact residual| of successful warm settles, m.
    pub warm_residual_m: Option<Quantiles>,
    /// Iterations of successful cold settles.
    pub cold_iterations: Option<Quantiles>,
    /// Iterations of successful warm settles.
    pub warm_iterations: Option<Quantiles>,
    /// Cold failure kinds with counts.
    pub failures: Vec<(String, usize)>,
}

/// Merges the batches of one level.
pub fn summarise(rho_m: f64, batches: &[&SettleBatch]) -> SettleSummary {
    let sum = |f: fn(&SettleBatch) -> usize| batches.iter().map(|b| f(b)).sum::<usize>();
    let time = |f: fn(&SettleBatch) -> f64| batches.iter().map(|b| f(b)).sum::<f64>();
    let cat = |f: fn(&SettleBatch) -> &Vec<f64>| {
        batches
            .iter()
            .flat_map(|b| f(b).iter().copied())
            .collect::<Vec<f64>>()
    };
    let mut failures: Vec<(String, usize)> = Vec::new();
    for (k, n) in batches.iter().flat_map(|b| b.failures.iter()) {
        match failures.iter_mut().find(|(m, _)| m == k) {
            Some((_, c)) => *c += n,
            None => failures.push((k.clone(), *n)),
        }
    }
    let poses = sum(|b| b.poses);
    let warm_tried = sum(|b| b.warm_tried);
    SettleSummary {
        roughness_m: rho_m,
        terrains: batches.len(),
        poses,
        cold_ok: sum(|b| b.cold_ok),
        warm_tried,
        warm_ok: sum(|b| b.warm_ok),
        cold_per_s: poses as f64 / time(|b| b.cold_time_s),
        warm_per_s: warm_tried as f64 / time(|b| b.warm_time_s),
        cold_residual_m: Quantiles::of(cat(|b| &b.cold_residuals_m)),
        warm_residual_m: Quantiles::of(cat(|b| &b.warm_residuals_m)),
        cold_iterations: Quantiles::of(cat(|b| &b.cold_iterations)),
        warm_iterations: Quantiles::of(cat(|b| &b.warm_iterations)),
        failures,
    }
}

/// Which settle pattern [`profile`] repeats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SettlePattern {
    /// No seed (best-fit-plane guess).
    Cold,
    /// Seeded by the configuration settled 2 cm behind along the heading (the bench
    /// `suspension/rocky7_disc_warm_2cm`).
    Warm,
    /// A chain of settles 2.5 cm apart, each seeded by the previous one (the forward
    /// simulator's pattern).
    Chain,
    /// `Settler::sensitivity` of a settled configuration.
    Sensitivity,
}

/// Repeats `calls` settles of `pattern` with Rocky 7 (disc contact, default options) on the
/// two-wave oracle terrain over 64 fixed poses in [−1.4, 1.4]² (as the criterion bench does),
/// for instruction counting: run it under callgrind with two call counts and divide the
/// difference, so the set-up cancels. Returns a hash of every result (z, roll, pitch, joints,
/// residual, iterations) to check that a change leaves them bit for bit the same.
///
/// # Errors
/// A settle that fails (none does on this terrain).
pub fn profile(pattern: SettlePattern, calls: usize) -> Result<u64, ExperimentError> {
    use roughtraj_suspension::{ContactModel, RockerBogie, SettleOptions, Settler};
    let terrain = roughtraj_testkit::oracle_waves()?;
    let mut rng = SeededRng::new(0x9E37_79B9_7F4A_7C15);
    let poses: Vec<PlanarPose> = (0..64)
        .map(|_| PlanarPose {
            x: rng.uniform(-1.4, 1.4),
            y: rng.uniform(-1.4, 1.4),
            yaw: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        })
        .collect();
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )?;
    let back = |p: &PlanarPose, d: f64| PlanarPose {
        x: p.x - d * p.yaw.cos(),
        y: p.y - d * p.yaw.sin(),
        yaw: p.yaw,
    };
    let seeds = poses
        .iter()
        .map(|p| settler.settle(&terrain, back(p, 0.02), None, &[]))
        .collect::<Result<Vec<_>, _>>()?;
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    let mut fold = |v: f64| hash = (hash ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
    let mix = |c: &roughtraj_suspension::Configuration, fold: &mut dyn FnMut(f64)| {
        for v in [c.z, c.roll, c.pitch, c.max_residual, c.iterations as f64]
            .into_iter()
            .chain(c.joints().iter().copied())
        {
            fold(v);
        }
    };
    let mut chain = seeds.first().cloned();
    let mut chain_pose = poses.first().copied().unwrap_or(PlanarPose {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    });
    for k in 0..calls {
        let i = k % poses.len();
        match pattern {
            SettlePattern::Cold => mix(&settler.settle(&terrain, poses[i], None, &[])?, &mut fold),
            SettlePattern::Warm => mix(
                &settler.settle(&terrain, poses[i], seeds.get(i), &[])?,
                &mut fold,
            ),
            SettlePattern::Chain => {
                if i == 0 {
                    chain_pose = back(&poses[0], 0.0);
                    chain = seeds.first().cloned();
                }
                chain_pose = back(&chain_pose, -0.025);
                let c = settler.settle(&terrain, chain_pose, chain.as_ref(), &[])?;
                mix(&c, &mut fold);
                chain = Some(c);
            }
            SettlePattern::Sensitivity => {
                let s = settler.sensitivity(&terrain, &seeds[i], &[])?;
                fold(s.x.z + s.y.pitch + s.yaw.roll);
            }
        }
    }
    Ok(hash)
}
