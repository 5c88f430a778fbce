//! What `psoc explore` writes: the table it prints, `explore.md`, `explore.csv` and
//! `explore.json`.

use super::measure::{Exploration, SourceResult};
use super::signature::{MAX_LAG, MOVE_EPS};
use crate::error::Result;
use crate::report::format::csv_line;
use std::path::Path;

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

fn fp(p: f64) -> String {
    if !p.is_finite() {
        "—".into()
    } else if p < 0.001 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The lags (1-based) flagged in `flags`, or `none`.
fn lags(flags: &[bool]) -> String {
    let l: Vec<String> = flags
        .iter()
        .enumerate()
        .filter(|(_, r)| **r)
        .map(|(k, _)| (k + 1).to_string())
        .collect();
    if l.is_empty() { "none".into() } else { l.join(", ") }
}

fn label(r: &SourceResult) -> String {
    if r.index == 0 {
        "ideal (reference)".to_string()
    } else {
        format!("{} `{}`", r.index, r.spec)
    }
}

/// The table of `psoc explore`: one row per source and action dimension (Markdown).
pub fn markdown_table(ex: &Exploration) -> String {
    let ou = &ex.ou;
    let mut s = String::new();
    s.push_str(
        "| source | dim | moved | var Δa | var ratio to ideal | p (Holm) | mean abs Δa | lag-1 acf | ideal | lag-5 acf | \
         ideal | lags told from ideal | mask-noise acf lag 1 | lag 5 | lags told from 0 | OU lag 1 / 5 |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in std::iter::once(&ex.ideal).chain(&ex.sources) {
        for (d, sig) in r.dims.iter().enumerate() {
            let id = &ex.ideal.dims[d];
            let o = &ou.sampled[d];
            let tm = &r.temporal;
            let (ratio, p, told) = match &r.comparison {
                Some(c) if !c.dims[d].tested => (f(c.dims[d].var_ratio, 3), "frozen".into(), "frozen".into()),
                Some(c) => (
                    f(c.dims[d].var_ratio, 3),
                    fp(c.dims[d].var_p_holm),
                    lags(&c.dims[d].acf_differs),
                ),
                None => ("1".into(), "—".into(), "—".into()),
            };
            let told0 = if tm.tested[d] {
                lags(&tm.differs[d])
            } else {
                "frozen".into()
            };
            s.push_str(&format!(
                "| {} | {d} | {:.0} % | {} | {ratio} | {p} | {} | {} | {} | {} | {} | {told} | {} | {} | {told0} | {} / {} |\n",
                label(r),
                100.0 * sig.moved,
                f(sig.var, 4),
                f(sig.mean_abs, 3),
                f(sig.acf[0], 3),
                f(id.acf[0], 3),
                f(sig.acf[4], 3),
                f(id.acf[4], 3),
                f(tm.acf[d][0], 3),
                f(tm.acf[d][4], 3),
                f(o.acf[0], 3),
                f(o.acf[4], 3),
            ));
        }
    }
    s
}

/// `explore.md`: what was measured, how, and the table.
pub fn markdown(ex: &Exploration) -> String {
    let r = &ex.run;
    let p = &ex.path;
    let st = &ex.settings;
    let ou = &ex.ou;
    let mut s = format!("# Exploration signature of `{}`\n\n", r.dir);
    s.push_str(&format!(
        "Policy: {} on {} after {} epochs, keep {} at {} ({} mask bits per step), {} action dimensions. \
         State path: {} steps of the clean policy (float actor, dropout off, no OU noise) from reset seed {}, \
         {} episodes ({} completed, mean {:.1} steps, mean clean return {}). Δa = clip(μ_mask) − clip(μ_clean) \
         with a fresh mask per step from each source (the float acting path), in action units ([−1, 1]); \
         *moved* is the share of steps with |Δa| > {MOVE_EPS:e}; a dimension whose Δa stays below that (a \
         saturated tanh output) is *frozen*: reported, not tested, and left out of the families.\n\n",
        format!("{:?}", r.algo).to_uppercase(),
        r.env,
        r.epochs,
        r.keep,
        r.dropout_at.join(", "),
        r.mask_bits_per_step,
        r.action_dim,
        p.steps,
        p.env_seed,
        p.episodes,
        p.completed_episodes,
        p.mean_episode_steps,
        f(p.clean_return_mean, 1),
    ));
    s.push_str(&format!(
        "Autocorrelations of Δa: within episodes, pooled (pairs across a reset left out), centred on the mean \
         over all steps; they include what the states give Δa (its state-dependent mean). The *mask-noise* \
         autocorrelation is that of e = (Δa − Δa′)/√2, Δa′ from an independent copy of the same source on the \
         same states: the state-driven part cancels, leaving the exploration noise the masks add (the analogue \
         of OU's ρ_k). OU reference (rllab: θ {}, σ {}, dt {}): ρ_1 = {:.3}, ρ_5 = {:.3} analytically, \
         stationary variance {:.4}; the table shows it sampled on the same episodes with the same estimator \
         (seed {}).\n\n",
        ou.theta, ou.sigma, ou.dt, ou.acf_analytic[0], ou.acf_analytic[4], ou.var_stationary, ou.seed
    ));
    let pairs = pairs_of(ex);
    s.push_str(&format!(
        "Tests, α = {} family-wise per source and family, Holm within the family, B = {} randomizations each, \
         two-sided; sample per source: {} steps (variance), {} within-episode pairs at lag 1 … {} at lag \
         {MAX_LAG} (autocorrelations). (1) *Against ideal masks* (reference masks seed {}): paired swap test — \
         at each step the two sources' Δa at that state swapped with probability ½, exact under the null \
         that the source's masks are ideal masks; families: the variance ratios of the {} dimensions, the lag \
         differences of the dimensions × {MAX_LAG} lags. (2) *Mask noise against 0*: sign flips of e, exact \
         under the null that the source's masks are independent across steps (whatever their law per step); \
         family: dimensions × {MAX_LAG} lags. Frozen dimensions are left out of every family (family sizes in \
         explore.json). Seeds of every source's masks, twin, swaps and flips in explore.json.\n\n",
        st.alpha,
        st.permutations,
        p.steps,
        pairs.first().copied().unwrap_or(0),
        pairs.last().copied().unwrap_or(0),
        ex.ideal.mask_seed,
        r.action_dim,
    ));
    s.push_str(&markdown_table(ex));
    s.push_str("\nVerdicts per source (Holm, α per family; the smallest differences each test sees with 80 % power at its first Holm step):\n\n");
    for x in std::iter::once(&ex.ideal).chain(&ex.sources) {
        let t = &x.temporal;
        let vs = match &x.comparison {
            Some(c) => format!(
                "against ideal: variance {}, autocorrelation {} (lag-1 difference ≥ {:.3}; swaps seed {}); ",
                if c.var_differs { "differs" } else { "not detected" },
                if c.acf_differs { "differs" } else { "not detected" },
                c.mde_lag1,
                c.seed
            ),
            None => String::new(),
        };
        s.push_str(&format!(
            "* {} ({}, keep {:.4}, masks seed {}): {vs}mask-noise autocorrelation {} (lag 1 ≥ {:.3}; twin seed {}, \
             flips seed {}).\n",
            label(x),
            x.architecture,
            x.keep_p,
            x.mask_seed,
            if t.any_differs { "differs from 0" } else { "not detected" },
            t.mde_lag1,
            t.twin_seed,
            t.seed,
        ));
    }
    if let Some(x) = ex.sources.iter().find(|x| x.lanes.is_some()) {
        s.push_str(&format!(
            "\nLane geometry ({} bits per step from {} interleaved lanes): lags at which unit pairs (j at t, j′ at \
             t+k) read the same lane, and how many read the same cycle:\n\n| lag | unit pairs on one lane | lane \
             evaluations apart | unit pairs in one cycle (mean over phases) |\n|---|---|---|---|\n",
            r.mask_bits_per_step,
            x.lanes.unwrap_or(0)
        ));
        for l in &x.lane_sharing {
            let apart: Vec<String> = l.cycles_apart.iter().map(|c| c.to_string()).collect();
            s.push_str(&format!(
                "| {} | {} | {} | {:.2} |\n",
                l.lag,
                l.unit_pairs,
                if apart.is_empty() {
                    "—".into()
                } else {
                    apart.join(", ")
                },
                l.same_cycle_pairs
            ));
        }
    }
    s
}

fn pairs_of(ex: &Exploration) -> Vec<usize> {
    ex.sources
        .first()
        .and_then(|x| x.comparison.as_ref())
        .map(|c| c.pairs_per_lag.clone())
        .unwrap_or_default()
}

/// Columns of `explore.csv` (one row per source and action dimension; OU rows at the end).
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "source_index",
        "masks_spec",
        "architecture",
        "action_dim_index",
        "steps_n",
        "episodes_n",
        "keep_p_source",
        "mask_seed",
        "delta_a_mean_action_units",
        "delta_a_var_action_units_sq",
        "delta_a_mean_abs_action_units",
        "delta_a_moved_fraction_of_steps",
        "tested_not_frozen",
        "var_ratio_to_ideal",
        "var_p_swap_two_sided",
        "var_p_holm_over_dims",
        "var_differs_at_alpha",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}_minus_ideal"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}_p_holm_over_dims_x_lags"));
    }
    h.push("mask_noise_tested_not_frozen".into());
    h.push("mask_noise_var_action_units_sq".into());
    for k in 1..=MAX_LAG {
        h.push(format!("mask_noise_acf_lag{k}"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("mask_noise_acf_lag{k}_p_holm_over_dims_x_lags"));
    }
    for s in [
        "randomizations_n",
        "swap_seed",
        "twin_seed",
        "flip_seed",
        "alpha_familywise",
        "mde_lag1_acf_diff_80pct_power",
        "mde_lag1_mask_noise_acf_80pct_power",
    ] {
        h.push(s.into());
    }
    h
}

fn csv_number(v: f64) -> String {
    crate::report::format::csv_num(Some(v).filter(|x| x.is_finite()))
}

/// `explore.csv`.
pub fn csv(ex: &Exploration) -> String {
    let width = csv_header().len();
    let mut out = csv_line(&csv_header());
    let n = ex.path.steps.to_string();
    let e = ex.path.episodes.to_string();
    let empty = String::new;
    for r in std::iter::once(&ex.ideal).chain(&ex.sources) {
        let t = &r.temporal;
        for (d, sig) in r.dims.iter().enumerate() {
            let c = r.comparison.as_ref();
            let cd = c.map(|c| &c.dims[d]);
            let mut row = vec![
                r.index.to_string(),
                r.spec.clone(),
                r.architecture.clone(),
                d.to_string(),
                n.clone(),
                e.clone(),
                csv_number(r.keep_p),
                r.mask_seed.to_string(),
                csv_number(sig.mean),
                csv_number(sig.var),
                csv_number(sig.mean_abs),
                csv_number(sig.moved),
                cd.map_or_else(empty, |c| c.tested.to_string()),
                cd.map_or_else(|| "1".into(), |c| csv_number(c.var_ratio)),
                cd.map_or_else(empty, |c| csv_number(c.var_p)),
                cd.map_or_else(empty, |c| csv_number(c.var_p_holm)),
                cd.map_or_else(empty, |c| c.var_differs.to_string()),
            ];
            row.extend(sig.acf.iter().map(|&v| csv_number(v)));
            for k in 0..MAX_LAG {
                row.push(cd.map_or_else(empty, |c| csv_number(c.acf_diff[k])));
            }
            for k in 0..MAX_LAG {
                row.push(cd.map_or_else(empty, |c| csv_number(c.acf_p_holm[k])));
            }
            row.push(t.tested[d].to_string());
            row.push(csv_number(t.noise_var[d]));
            row.extend(t.acf[d].iter().map(|&v| csv_number(v)));
            row.extend(t.p_holm[d].iter().map(|&v| csv_number(v)));
            row.push(t.permutations.to_string());
            row.push(c.map_or_else(empty, |c| c.seed.to_string()));
            row.push(t.twin_seed.to_string());
            row.push(t.seed.to_string());
            row.push(csv_number(t.alpha));
            row.push(c.map_or_else(empty, |c| csv_number(c.mde_lag1)));
            row.push(csv_number(t.mde_lag1));
            debug_assert_eq!(row.len(), width);
            out.push_str(&csv_line(&row));
        }
    }
    // OU: sampled on the path's episodes, and the analytic process.
    for (d, sig) in ex.ou.sampled.iter().enumerate() {
        for sampled in [true, false] {
            let mut row = vec![
                String::new(),
                if sampled { "ou-sampled" } else { "ou-analytic" }.to_string(),
                format!("OU theta {} sigma {} dt {}", ex.ou.theta, ex.ou.sigma, ex.ou.dt),
                d.to_string(),
                n.clone(),
                e.clone(),
                String::new(),
                if sampled {
                    ex.ou.seed.to_string()
                } else {
                    String::new()
                },
                if sampled { csv_number(sig.mean) } else { "0".into() },
                csv_number(if sampled { sig.var } else { ex.ou.var_stationary }),
                if sampled {
                    csv_number(sig.mean_abs)
                } else {
                    String::new()
                },
                String::new(),
            ];
            row.extend(std::iter::repeat_n(String::new(), 5));
            let acf = if sampled { &sig.acf } else { &ex.ou.acf_analytic };
            row.extend(acf.iter().map(|&v| csv_number(v)));
            row.resize(width, String::new());
            out.push_str(&csv_line(&row));
        }
    }
    out
}

/// Write `explore.md`, `explore.csv` and `explore.json` into `out` (each atomically).
pub fn write(ex: &Exploration, out: &Path) -> Result<()> {
    crate::report::write_atomic(&out.join("explore.md"), markdown(ex).as_bytes())?;
    crate::report::write_atomic(&out.join("explore.csv"), csv(ex).as_bytes())?;
    crate::report::write_json(&out.join("explore.json"), ex)
}
