//! The replay's output: a table row per touchdown and a per-foot summary, or one JSON line per
//! touchdown (the fields of `footstrike eval`'s output plus `time`, `foot`, `strike_pattern`
//! and the state sent).

use footstrike_model::StrikePattern;
use footstrike_msgs::Foot;
use footstrike_msgs::json::{ResultLine, error_message};
use serde_json::{Value, json};

use crate::plan::Item;
use crate::replay::Outcome;

fn foot_name(f: Foot) -> &'static str {
    match f {
        Foot::Left => "left",
        Foot::Right => "right",
        Foot::Unknown => "unknown",
    }
}

/// Overstride (paper section 2.2): the shank leans back at touchdown, `beta > 0` (the knee
/// behind the ankle, the foot landing in front of the body).
pub fn overstride(beta: f64) -> bool {
    beta > 0.0
}

/// The JSON line of one touchdown.
pub fn json_line(item: &Item, outcome: &Outcome) -> String {
    let mut v = match outcome {
        Outcome::Result(r) => serde_json::to_value(ResultLine::from_impact_result_v2(item.id, r)),
        Outcome::Error(e) => serde_json::to_value(ResultLine::error(Some(item.id), e.clone())),
    }
    .expect("a result line serialises");
    let obj = v.as_object_mut().expect("a result line is an object");
    obj.insert("time".into(), json!(item.time_s));
    obj.insert("foot".into(), json!(foot_name(item.foot)));
    if let Ok(s) = &item.state {
        let pattern = item
            .pattern()
            .map_or(Value::Null, |p| Value::from(p.abbreviation()));
        obj.insert("strike_pattern".into(), pattern);
        if let Some(st) = &item.strike {
            obj.insert(
                "strike".into(),
                json!({
                    "model_index": st.model_index,
                    "pattern_index": st.pattern_index,
                    "pattern_definition": st.pattern_definition,
                    "pattern_uses": st.pattern_definition.describe(),
                    "cop_from_heel_m": st.cop_from_heel_m,
                    "heel_to_toe_m": st.heel_to_toe_m,
                    "foot_length_m": st.foot_length_m,
                    "foot_length_source": st.foot_length_source,
                    "model_index_uses": st.foot_length_source.describe(),
                }),
            );
        }
        obj.insert(
            "filled".into(),
            json!(
                item.filled
                    .iter()
                    .map(|f| json!({"marker": f.marker, "methods": f.methods, "first_frame": f.first_frame, "last_frame": f.last_frame, "frames": f.frames}))
                    .collect::<Vec<_>>()
            ),
        );
        if let Some(l) = item.label {
            obj.insert("strike_label".into(), json!(l.abbreviation()));
        }
        if let Some(m) = &item.measured {
            obj.insert("measured".into(), json!(m));
        }
        obj.insert(
            "state".into(),
            json!({
                "strike_index": s.strike_index,
                "strike_source": item.strike_source,
                "q": s.q,
                "qdot": s.qdot,
                "body_id": s.body_id,
                "source": { "pipeline": s.source.pipeline, "subject": s.source.subject, "foot": foot_name(s.source.foot()) },
                "sequence": s.sequence,
            }),
        );
    }
    serde_json::to_string(&v).expect("JSON values serialise")
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (mean, sd)
}

/// The table's header line.
pub const TABLE_HEADER: &str = "  time_s  foot    s     s_pat  pattern  shank_deg  overstride  T_c/T    m_e_kg   mu_c   | \
         tc_ms  ip_bw  valr   vilr   ap_bw  meAL_kg  meCS_kg\n";

/// The table: a header, one row per touchdown ([`table_row`]), and the per-foot summary.
pub fn table(items: &[Item], outcomes: &[Outcome]) -> String {
    let mut s = String::from(TABLE_HEADER);
    for (it, o) in items.iter().zip(outcomes) {
        s.push_str(&table_row(it, o));
    }
    s.push_str(&summary(items, outcomes));
    s
}

/// The table's row of one touchdown (with a `filled:` line under it when markers were filled
/// in the frames it uses), newline-terminated.
pub fn table_row(it: &Item, o: &Outcome) -> String {
    let mut s = String::new();
    let time = it
        .time_s
        .map_or("       -".to_string(), |t| format!("{t:8.3}"));
    let foot = foot_name(it.foot);
    match (&it.state, o) {
        (Ok(st), Outcome::Result(r)) if r.is_ok() => {
            let beta = st.q[3].to_degrees();
            let s_pat = it.strike.map_or(st.strike_index, |k| k.pattern_index);
            s.push_str(&format!(
                "{time}  {foot:<6} {:5.2}  {:5.2}   {}     {:7.1}    {:<10}  {:6.3}  {:7.2}  {:6.3}\n",
                st.strike_index,
                s_pat,
                it.pattern().map_or("-  ", |p| p.abbreviation()),
                beta,
                if overstride(st.q[3]) { "yes" } else { "no" },
                r.cmske_ratio,
                r.effective_mass,
                r.critical_friction,
            ));
            s.pop();
            s.push_str(&measured_cells(it.measured.as_ref()));
            s.push('\n');
        }
        (_, Outcome::Result(r)) => {
            s.push_str(&format!(
                "{time}  {foot:<6} rejected: {}\n",
                error_message(r)
            ));
        }
        (_, Outcome::Error(e)) => s.push_str(&format!("{time}  {foot:<6} error: {e}\n")),
    }
    if !it.filled.is_empty() {
        let list: Vec<String> = it.filled.iter().map(|f| f.to_string()).collect();
        s.push_str(&format!("                 filled: {}\n", list.join(", ")));
    }
    s
}

fn opt(v: Option<f64>, width: usize, prec: usize) -> String {
    v.map_or(format!("{:>width$}", "-"), |x| format!("{x:>width$.prec$}"))
}

/// The plate's columns of a table row.
fn measured_cells(m: Option<&crate::measured::Measured>) -> String {
    let Some(m) = m else {
        return "   |".to_string();
    };
    format!(
        "   | {} {} {} {} {} {}  {}",
        opt(m.contact_time_s.map(|t| t * 1000.0), 5, 0),
        opt(m.impact_peak.map(|p| p.bw), 6, 2),
        opt(m.valr_bw_per_s, 6, 0),
        opt(m.vilr_bw_per_s, 6, 0),
        opt(m.active_peak.map(|p| p.bw), 6, 2),
        opt(m.effective_mass_al_kg, 8, 2),
        opt(m.effective_mass_cs_kg, 7, 2),
    )
}

/// Mean +/- SD of the present values, `-` without any.
fn mean_sd_text(v: &[Option<f64>], scale: f64, prec: usize) -> String {
    let x: Vec<f64> = v.iter().flatten().map(|x| x * scale).collect();
    if x.is_empty() {
        return "-".into();
    }
    let (m, sd) = mean_sd(&x);
    format!("{m:.prec$}+/-{sd:.prec$}")
}

/// The per-foot means of the plate's numbers, or `None` without any measured step.
fn measured_means(rows: &[&Item]) -> Option<(String, [f64; 5])> {
    let ms: Vec<&crate::measured::Measured> =
        rows.iter().filter_map(|it| it.measured.as_ref()).collect();
    if ms.is_empty() {
        return None;
    }
    let col = |f: &dyn Fn(&crate::measured::Measured) -> Option<f64>| -> Vec<Option<f64>> {
        ms.iter().map(|m| f(m)).collect()
    };
    let tc = col(&|m| m.contact_time_s);
    let ft = col(&|m| m.flight_time_s);
    let ip = col(&|m| m.impact_peak.map(|p| p.bw));
    let valr = col(&|m| m.valr_bw_per_s);
    let vilr = col(&|m| m.vilr_bw_per_s);
    let ap = col(&|m| m.active_peak.map(|p| p.bw));
    let al = col(&|m| m.effective_mass_al_kg);
    let cs = col(&|m| m.effective_mass_cs_kg);
    let peaks = ip.iter().flatten().count();
    let window = if peaks == ms.len() {
        "20-80 % of the impact peak"
    } else if peaks == 0 {
        "3-12 % of stance, no impact peak"
    } else {
        "20-80 % of the impact peak, or 3-12 % of stance without one"
    };
    let text = format!(
        "        plate ({:.0} Hz{}): contact {} ms  flight {} ms  impact peak {} BW in {peaks} of {} steps  VALR {} BW/s  VILR {} BW/s ({window})  active peak {} BW  m_eff {} kg (Addison & Lieberman), {} kg (Chi & Schmitt)\n",
        ms[0].rate_hz,
        if ms[0].filtered {
            ", 50 Hz low-pass"
        } else {
            ", unfiltered"
        },
        mean_sd_text(&tc, 1000.0, 0),
        mean_sd_text(&ft, 1000.0, 0),
        mean_sd_text(&ip, 1.0, 2),
        ms.len(),
        mean_sd_text(&valr, 1.0, 0),
        mean_sd_text(&vilr, 1.0, 0),
        mean_sd_text(&ap, 1.0, 2),
        mean_sd_text(&al, 1.0, 2),
        mean_sd_text(&cs, 1.0, 2),
    );
    let mean = |v: &[Option<f64>]| {
        let x: Vec<f64> = v.iter().flatten().copied().collect();
        mean_sd(&x).0
    };
    Some((
        text,
        [mean(&tc), mean(&valr), mean(&ap), mean(&al), mean(&cs)],
    ))
}

/// Per-foot mean and SD of the strike index, shank angle, `T_c/T`, `m_e` and `mu_c` over the
/// evaluated touchdowns, plus counts of the patterns and of the touchdowns without a result.
pub fn summary(items: &[Item], outcomes: &[Outcome]) -> String {
    let mut s = String::from("\nper foot (mean +/- SD over evaluated touchdowns)\n");
    for foot in [Foot::Left, Foot::Right, Foot::Unknown] {
        let rows: Vec<_> = items
            .iter()
            .zip(outcomes)
            .filter(|(it, _)| it.foot == foot)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let ok: Vec<_> = rows
            .iter()
            .filter_map(|(it, o)| match (&it.state, o) {
                (Ok(st), Outcome::Result(r)) if r.is_ok() => Some((st, r)),
                _ => None,
            })
            .collect();
        let calls: Vec<StrikePattern> = rows
            .iter()
            .filter(|(_, o)| matches!(o, Outcome::Result(r) if r.is_ok()))
            .filter_map(|(it, _)| it.pattern())
            .collect();
        let col = |f: &dyn Fn(
            &(
                &footstrike_msgs::TouchdownState,
                &footstrike_msgs::ImpactResultV2,
            ),
        ) -> f64| { mean_sd(&ok.iter().map(f).collect::<Vec<_>>()) };
        let (si, si_sd) = col(&|(st, _)| st.strike_index);
        let (b, b_sd) = col(&|(st, _)| st.q[3].to_degrees());
        let (tc, tc_sd) = col(&|(_, r)| r.cmske_ratio);
        let (me, me_sd) = col(&|(_, r)| r.effective_mass);
        let (mu, mu_sd) = col(&|(_, r)| r.critical_friction);
        let mut pats = [0usize; 3];
        for p in &calls {
            pats[*p as usize] += 1;
        }
        s.push_str(&format!(
            "{:<7} n={:<3} s {:.2}+/-{:.2}  shank {:.1}+/-{:.1} deg  T_c/T {:.3}+/-{:.3}  m_e {:.2}+/-{:.2} kg  mu_c {:.3}+/-{:.3}  RFS/MFS/FFS {}/{}/{}  without result {}\n",
            foot_name(foot),
            ok.len(),
            si, si_sd, b, b_sd, tc, tc_sd, me, me_sd, mu, mu_sd,
            pats[0], pats[1], pats[2],
            rows.len() - ok.len(),
        ));
        let plain: Vec<&Item> = rows.iter().map(|(it, _)| *it).collect();
        if let Some((text, _)) = measured_means(&plain) {
            s.push_str(&text);
        }
        if let Some(label) = rows.iter().find_map(|(it, _)| it.label) {
            let agree = calls.iter().filter(|&&p| p == label).count();
            let majority = crate::strike::majority(&calls)
                .map_or("-".to_string(), |(p, _)| p.abbreviation().to_string());
            s.push_str(&format!(
                "        dataset label {} ({}): {agree} of {} steps agree, majority call {majority}\n",
                label.abbreviation(),
                crate::fukuchi_info::label_name(label),
                calls.len(),
            ));
        }
    }
    let sides: Vec<Option<[f64; 5]>> = [Foot::Left, Foot::Right]
        .iter()
        .map(|&f| {
            let rows: Vec<&Item> = items.iter().filter(|it| it.foot == f).collect();
            measured_means(&rows).map(|(_, m)| m)
        })
        .collect();
    let model_me: Vec<f64> = [Foot::Left, Foot::Right]
        .iter()
        .map(|&f| {
            let v: Vec<f64> = items
                .iter()
                .zip(outcomes)
                .filter(|(it, _)| it.foot == f)
                .filter_map(|(_, o)| match o {
                    Outcome::Result(r) if r.is_ok() => Some(r.effective_mass),
                    _ => None,
                })
                .collect();
            mean_sd(&v).0
        })
        .collect();
    if let (Some(l), Some(r)) = (sides[0], sides[1]) {
        let si = |a: f64, b: f64| {
            crate::measured::symmetry_index(a, b).map_or("-".to_string(), |x| format!("{x:+.1} %"))
        };
        s.push_str(&format!(
            "symmetry index (Robinson et al. 1987, 100 (R - L) / (0.5 (R + L)), of the means): contact time {}  VALR {}  active peak {}  m_eff {} (A&L) {} (C&S)  model m_e {}\n",
            si(l[0], r[0]),
            si(l[1], r[1]),
            si(l[2], r[2]),
            si(l[3], r[3]),
            si(l[4], r[4]),
            si(model_me[0], model_me[1]),
        ));
    }
    s.push_str(&lengths_note(items));
    s
}

/// Which lengths the strike indices use, once per definition found among the items.
pub fn lengths_note(items: &[Item]) -> String {
    let mut seen: Vec<String> = Vec::new();
    for it in items {
        let Some(st) = &it.strike else { continue };
        let line = format!(
            "pattern by the {}; model s: COP from the heel / {} ({})",
            st.pattern_definition.describe(),
            match (st.foot_length_source, st.foot_length_m) {
                (crate::strike::FootLengthSource::HeelToToe, _) | (_, None) =>
                    "the foot length".to_string(),
                (_, Some(l)) => format!("{l:.3} m"),
            },
            st.foot_length_source.describe(),
        );
        if !seen.contains(&line) {
            seen.push(line);
        }
    }
    seen.iter().map(|l| format!("{l}\n")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use footstrike_msgs::{ImpactResultV2, SourceId, StatusCode, TouchdownState};

    fn item(id: u64, foot: Foot, s: f64, beta: f64) -> Item {
        Item {
            id,
            time_s: Some(id as f64 * 0.35),
            foot,
            state: Ok(TouchdownState::new(
                SourceId::new(1, 1, foot),
                id,
                s,
                [0.0, 0.0, 0.0, beta, 0.3],
                [2.0, -1.0, 0.0, 0.0, 0.0],
            )),
            strike_source: None,
            strike: None,
            label: None,
            filled: Vec::new(),
            measured: None,
        }
    }

    fn ok(ratio: f64) -> Outcome {
        Outcome::Result(ImpactResultV2 {
            cmske_ratio: ratio,
            effective_mass: 10.0 * ratio,
            critical_friction: 0.1,
            ..ImpactResultV2::default()
        })
    }

    #[test]
    fn table_rows_and_summary() {
        let items = vec![
            item(0, Foot::Left, 0.1, 0.2),
            item(1, Foot::Right, 0.8, -0.1),
            item(2, Foot::Left, 0.2, 0.1),
            Item {
                state: Err("a landmark is missing".into()),
                ..item(3, Foot::Right, 0.0, 0.0)
            },
        ];
        let outcomes = vec![
            ok(0.5),
            ok(0.1),
            ok(0.7),
            Outcome::Error("a landmark is missing".into()),
        ];
        let t = table(&items, &outcomes);
        let lines: Vec<&str> = t.lines().collect();
        assert!(
            lines[1].contains("left") && lines[1].contains("RFS") && lines[1].contains("yes"),
            "{t}"
        );
        assert!(lines[2].contains("FFS") && lines[2].contains(" no "), "{t}");
        assert!(lines[4].contains("error: a landmark is missing"), "{t}");
        // Left: T_c/T 0.5 and 0.7: mean 0.6, sample SD 0.141.
        let left = lines.iter().find(|l| l.starts_with("left ")).unwrap();
        assert!(
            left.contains("n=2") && left.contains("T_c/T 0.600+/-0.141"),
            "{left}"
        );
        let right = lines.iter().find(|l| l.starts_with("right ")).unwrap();
        assert!(
            right.contains("n=1") && right.contains("without result 1"),
            "{right}"
        );
    }

    #[test]
    fn json_lines_carry_eval_fields_and_the_state() {
        let it = item(5, Foot::Right, 0.25, 0.2);
        let v: Value = serde_json::from_str(&json_line(&it, &ok(0.9))).unwrap();
        assert_eq!(v["id"], 5);
        assert_eq!(v["status"], "ok");
        assert_eq!(v["cmske_ratio"], 0.9);
        assert_eq!(v["foot"], "right");
        assert_eq!(v["strike_pattern"], "RFS");
        assert_eq!(v["time"], 1.75);
        assert_eq!(v["state"]["q"][3], 0.2);
        assert_eq!(v["state"]["strike_index"], 0.25);
        let rejected = Outcome::Result(ImpactResultV2 {
            status: StatusCode::ZeroKineticEnergy as u32,
            ..ImpactResultV2::default()
        });
        let e: Value = serde_json::from_str(&json_line(&it, &rejected)).unwrap();
        assert_eq!(e["status"], "error");
        assert!(e["error"].as_str().unwrap().contains("kinetic energy"));
        assert!(e.get("cmske").is_none());
    }
}
