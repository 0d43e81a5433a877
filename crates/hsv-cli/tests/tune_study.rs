//! `hsv tune-study` end to end on a small manifest of 5 s runs: the results section, its figures,
//! its redrawing from `study.json`, a variant, and a bad manifest.

use std::path::{Path, PathBuf};

mod common;
use common::{hsv, root, scratch};

fn manifest(dir: &Path) -> PathBuf {
    let s = root().join("scenarios");
    let text = format!(
        r#"
seeds = [1, 2, 3]
budget = 4
widen = false
pareto = true
pareto-per-seed = 2

[[cases]]
id = "case1"
title = "Case 1"
scenario = "{c1}"

[[cases]]
id = "case1a"
title = "Case 1 behind actuators"
scenario = "{c1a}"

[[methods]]
id = "smpc"
label = "SMPC"
tuned-on = "case1"
set = ["run.t-final-s=5.0"]
params = ["controller.smpc.v.t-s=1:3:log"]

[[methods]]
id = "tsmc"
label = "TSMC"
tuned-on = "case1"
control = "{tsmc}"
set = ["run.t-final-s=5.0"]
params = ["controller.tsmc.v.k=0.2:1:log"]

[variants.slow]
title = "50 Hz control"
set = ["run.control-period-s=0.02"]
pareto = false

[variants.floors]
title = "with the flight floors"
feasibility = true
pareto = false
"#,
        c1 = s.join("case1-nominal.toml").display(),
        c1a = s.join("case1-actuators.toml").display(),
        tsmc = s.join("case1-tsmc.toml").display(),
    );
    let p = dir.join("tuning.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// `hsv tune-study MANIFEST --out OUT --results results.md EXTRA…` in `dir`, which must succeed;
/// returns its stderr.
fn study(dir: &Path, manifest: &str, out: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "tune-study",
        manifest,
        "--out",
        out,
        "--results",
        "results.md",
    ];
    args.extend_from_slice(extra);
    let r = hsv(dir, &args);
    let err = String::from_utf8_lossy(&r.stderr).into_owned();
    assert!(r.status.success(), "{err}");
    err
}

#[test]
fn the_study_writes_its_section_figures_and_record_and_redraws_them_alike() {
    let dir = scratch("ok");
    let m = manifest(&dir).display().to_string();
    std::fs::write(dir.join("results.md"), "# Results\n\nkept text\n").unwrap();
    let err = study(&dir, &m, "out", &["--jobs", "2"]);
    // three seeds cannot resolve anything at 5 % (2/C(6, 3) = 0.1): warned before and after
    assert_eq!(err.matches("warning: with 3 seeds").count(), 2, "{err}");
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    for needle in [
        "**Warning:** with 3 seeds",
        "| ΔJ vs first [95 % CI] | p | p (Holm) | verdict vs first |",
        "not resolved (n = 3 vs 3)",
    ] {
        assert!(md.contains(needle), "{needle}\n{md}");
    }
    assert!(md.starts_with("# Results\n\nkept text\n"));
    for needle in [
        "<!-- tuning:begin",
        "<!-- tuning:end -->",
        "### Case 1\n",
        "### Case 1 behind actuators",
        "**Verdict.**",
        "| rank | method |",
        "(figures/pareto-case1.png)",
        "### Boxes and edges",
    ] {
        assert!(md.contains(needle), "{needle}\n{md}");
    }
    for f in [
        "figures/pareto-case1.png",
        "figures/pareto-case1a.png",
        "out/study.json",
        "out/study.md",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    // redrawn from the record: the same section
    study(&dir, &m, "out", &["--from-record"]);
    assert_eq!(std::fs::read_to_string(dir.join("results.md")).unwrap(), md);

    // a variant has its own section beside the first, and its own figures
    study(&dir, &m, "out-slow", &["--variant", "slow"]);
    let md2 = std::fs::read_to_string(dir.join("results.md")).unwrap();
    assert!(md2.contains(&md[md.find("<!-- tuning:begin").unwrap()..]));
    assert!(md2.contains("<!-- tuning-slow:begin") && md2.contains("— 50 Hz control"));
    assert!(dir.join("figures/pareto-slow-case1.png").is_file());

    // with the feasibility floors: the record holds them and each seed's verdict, the section
    // says what they are and counts, per method, the feasible bests and the infeasible candidates
    let err = study(&dir, &m, "out-floors", &["--variant", "floors"]);
    let md3 = std::fs::read_to_string(dir.join("results.md")).unwrap();
    let floors = &md3[md3.find("<!-- tuning-floors:begin").unwrap()..];
    for needle in [
        "The searches judged feasibility (docs/tuning.md §12)",
        "| best seed | bests feasible | infeasible |",
    ] {
        assert!(floors.contains(needle), "{needle}\n{floors}");
    }
    assert!(err.contains(" infeasible"), "{err}");
    let record = std::fs::read_to_string(dir.join("out-floors/study.json")).unwrap();
    assert!(record.contains("\"disk_alpha\""), "{record}");
    assert!(
        record.contains("\"feasible\": true") || record.contains("\"feasible\": false"),
        "no seed was judged:\n{record}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_manifest_or_variant_stops_before_any_run_and_names_it() {
    let dir = scratch("bad");
    let m = manifest(&dir);
    let text = std::fs::read_to_string(&m).unwrap();
    // two problems of value: both reported, each at its line and key
    let bad = text
        .replace(
            "tuned-on = \"case1\"\ncontrol",
            "tuned-on = \"nope\"\ncontrol",
        )
        .replace("budget = 4", "budget = 0");
    std::fs::write(&m, &bad).unwrap();
    let line_of = |needle: &str| bad[..bad.find(needle).unwrap()].lines().count() + 1;
    let ms = m.display().to_string();
    let r = hsv(&dir, &["tune-study", &ms, "--out", "out"]);
    assert!(!r.status.success());
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        e.contains(&format!(
            "tuning.toml:{}:1: key `methods[1].tuned-on`: `nope` is not a case id (cases: case1, case1a)",
            line_of("tuned-on = \"nope\"")
        )) && e.contains(&format!(
            "tuning.toml:{}:1: key `budget`: must be at least 1",
            line_of("budget = 0")
        )),
        "{e}"
    );
    assert!(!dir.join("out").exists());
    std::fs::write(&m, text).unwrap();
    let r = hsv(
        &dir,
        &["tune-study", &ms, "--out", "out", "--variant", "fast"],
    );
    assert!(!r.status.success());
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("--variant fast") && e.contains("slow"), "{e}");
    assert!(!dir.join("out").exists());
    std::fs::remove_dir_all(&dir).ok();
}
