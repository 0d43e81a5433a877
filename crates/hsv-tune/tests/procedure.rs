//! The tuning study (`hsv tune-study`, `hsv_tune::procedure`) on a small manifest of 5 s runs: the
//! procedure's steps, its determinism, the flights on every case, and its manifest errors.

use std::path::{Path, PathBuf};

use hsv_tune::procedure::{Manifest, StudyOptions, StudyRecord, compose, run_study};

fn scenarios() -> PathBuf {
    hsv_scenario::workspace_root().join("scenarios")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hsv-procedure-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Two methods (the SMPC on its own tables, the TSMC from its file), two cases, two seeds; the
/// SMPC's T_V box sits far above its optimum so that its first seed's best is on the low edge.
fn manifest(dir: &Path, pareto: bool) -> PathBuf {
    let s = scenarios();
    let text = format!(
        r#"
seeds = [10, 2]
budget = 8
widen = true
max-widenings = 1
pareto = {pareto}
pareto-per-seed = 2

[[cases]]
id = "c1"
title = "Case 1"
scenario = "{c1}"

[[cases]]
id = "c2"
title = "Case 1 with actuators"
scenario = "{c2}"

[[methods]]
id = "smpc"
label = "SMPC"
tuned-on = "c1"
set = ["run.t-final-s=5.0"]
params = ["controller.smpc.v.t-s=2:2.2:log"]

[[methods]]
id = "tsmc"
label = "TSMC"
tuned-on = "c2"
control = "{tsmc}"
set = ["run.t-final-s=5.0"]
params = ["controller.tsmc.{{v,h,gamma,alpha,q}}.eta=0.5:2:log:scale"]
"#,
        c1 = s.join("case1-nominal.toml").display(),
        c2 = s.join("case1-actuators.toml").display(),
        tsmc = s.join("case1-tsmc.toml").display(),
    );
    let p = dir.join("tuning.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn options(out: &Path, jobs: usize, only: &[&str]) -> StudyOptions {
    StudyOptions {
        out: out.to_path_buf(),
        jobs,
        progress: false,
        log: false,
        only: only.iter().map(|s| s.to_string()).collect(),
        variant: None,
    }
}

#[test]
fn the_study_widens_then_searches_every_seed_and_flies_every_case() {
    let dir = temp_dir("steps");
    let m = manifest(&dir, true);
    let r: StudyRecord = run_study(&m, &options(&dir.join("out"), 2, &[])).unwrap();
    assert_eq!(r.methods.len(), 2);
    let smpc = &r.methods[0];
    // the low edge 2 moved out by the box span (÷1.1) once, and every seed searched that box
    assert_eq!(smpc.initial_box, ["controller.smpc.v.t-s=2:2.2:log"]);
    assert_ne!(smpc.final_box, smpc.initial_box);
    assert!(smpc.widening.iter().any(|l| l.contains("stopped")));
    assert_eq!(smpc.seeds.len(), 2);
    for s in &smpc.seeds {
        assert_eq!(s.flights.len(), 2);
        assert_eq!(s.flights[0].case, "c1");
        // the tuning case's flight is the search's own run of that candidate
        assert_eq!(s.flights[0].cost.to_bits(), s.best_cost.to_bits());
        assert!(s.flights[1].cost.is_finite());
    }
    // the other case was flown: at most 2 candidates per seed, and the tuning case has them all
    assert!(!smpc.pareto["c2"].is_empty() && smpc.pareto["c2"].len() <= 4);
    assert!(smpc.pareto["c1"].len() >= smpc.pareto["c2"].len());
    // the TSMC's control tables, on Case 2 where it was tuned, and on Case 1
    let tsmc = &r.methods[1];
    assert_eq!(tsmc.tuned_on, "c2");
    assert_eq!(
        tsmc.seeds[0].flights[1].cost.to_bits(),
        tsmc.seeds[0].best_cost.to_bits()
    );
    // the files
    let out = dir.join("out");
    for f in [
        "study.json",
        "smpc/seed10.search.csv",
        "smpc/seed2.search.csv",
        "smpc/seed10.round1.search.csv",
        "smpc/smpc.tuned.toml",
        "tsmc/on-c1.toml",
        "tsmc/tsmc.tuned.toml",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let tuned = std::fs::read_to_string(out.join("tsmc/tsmc.tuned.toml")).unwrap();
    assert!(tuned.contains("kind = \"tsmc\""));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_study_does_not_depend_on_threads_and_a_partial_run_keeps_the_rest() {
    let dir = temp_dir("det");
    let m = manifest(&dir, false);
    // three seeds: with two threads the two after the first search side by side
    let text = std::fs::read_to_string(&m).unwrap();
    std::fs::write(&m, text.replace("seeds = [10, 2]", "seeds = [10, 2, 5]")).unwrap();
    run_study(&m, &options(&dir.join("a"), 1, &[])).unwrap();
    run_study(&m, &options(&dir.join("b"), 2, &[])).unwrap();
    let read = |p: &str| {
        std::fs::read_to_string(dir.join(p))
            .unwrap()
            .replace(&dir.join("a").display().to_string(), "")
            .replace(&dir.join("b").display().to_string(), "")
    };
    assert_eq!(read("a/study.json"), read("b/study.json"));
    for f in [
        "smpc/seed2.search.csv",
        "smpc/seed5.search.csv",
        "tsmc/seed5.search.csv",
    ] {
        assert_eq!(read(&format!("a/{f}")), read(&format!("b/{f}")), "{f}");
    }
    // re-running one method keeps the other's results, in manifest order
    let r = run_study(&m, &options(&dir.join("a"), 2, &["tsmc"])).unwrap();
    assert_eq!(
        r.methods.iter().map(|x| x.id.as_str()).collect::<Vec<_>>(),
        ["smpc", "tsmc"]
    );
    assert_eq!(read("a/study.json"), read("b/study.json"));
    let e = run_study(&m, &options(&dir.join("a"), 2, &["nope"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--only nope"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compose_puts_the_control_tables_of_one_scenario_into_another() {
    let s = scenarios();
    let text = compose(
        &s.join("case2-uncertainty.toml"),
        Some(&s.join("case1-tsmc.toml")),
    )
    .unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    assert_eq!(doc["controller"]["kind"].as_str(), Some("tsmc"));
    // the case's own plant and perturbations stay
    let case2: toml::Table =
        toml::from_str(&std::fs::read_to_string(s.join("case2-uncertainty.toml")).unwrap())
            .unwrap();
    for (k, v) in &case2 {
        if k != "controller" && k != "observer" && k != "vehicle" {
            assert_eq!(&doc[k], v, "{k}");
        }
    }
    // observers the control scenario lacks are removed; the vehicle path loads from anywhere
    let elm = compose(
        &s.join("case1-nominal-elm.toml"),
        Some(&s.join("case1-nominal.toml")),
    )
    .unwrap();
    let doc: toml::Table = toml::from_str(&elm).unwrap();
    assert!(!doc.contains_key("observer"));
    assert!(Path::new(doc["vehicle"].as_str().unwrap()).is_absolute());
    hsv_scenario::parse_scenario(&text, &std::env::temp_dir().join("x.toml"), &[]).unwrap();
}

#[test]
fn manifest_errors_name_the_file_and_the_field() {
    let dir = temp_dir("bad");
    let ok = std::fs::read_to_string(manifest(&dir, false)).unwrap();
    for (from, to, says) in [
        ("seeds = [10, 2]", "seeds = []", "key `seeds`: is empty"),
        (
            "budget = 8",
            "budget = 0",
            "key `budget`: must be at least 1",
        ),
        (
            "tuned-on = \"c2\"",
            "tuned-on = \"c9\"",
            "`c9` is not a case id",
        ),
        (
            "widen = true",
            "widen = true\nwiden-twice = 1",
            "widen-twice",
        ),
        ("=2:2.2:log", "=2:2.2:logg", "key `methods[0].params[0]`"),
        (
            "id = \"tsmc\"",
            "id = \"smpc\"",
            "duplicate method id `smpc`",
        ),
        (
            "control = ",
            "on-seeds-of = \"smpc\"\ncontrol = ",
            "key `methods[1].on-seeds-of`: `smpc` has control tables the case's own",
        ),
        (
            "id = \"smpc\"\nlabel",
            "id = \"smpc\"\non-seeds-of = \"tsmc\"\nlabel",
            "`tsmc` is not a method earlier in the manifest (earlier: none)",
        ),
    ] {
        let p = dir.join("bad.toml");
        std::fs::write(&p, ok.replacen(from, to, 1)).unwrap();
        let e = Manifest::load(&p).unwrap_err().to_string();
        assert!(e.contains(says), "{to}: {e}");
        assert!(e.contains("bad.toml"), "{e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// An observer on the SMPC's seeds (`on-seeds-of`): its seed-k search and flights have the SMPC's
/// seed-k best under its own box, so its best flown again from the file with exactly those
/// settings reproduces its recorded metrics, and seeds with different SMPC bests differ.
#[test]
fn a_method_on_another_s_seeds_flies_each_seed_on_that_seed_s_best() {
    let dir = temp_dir("on-seeds");
    let s = scenarios();
    let text = format!(
        r#"
seeds = [10, 2]
budget = 4
widen = false
pareto = true
pareto-per-seed = 2

[[cases]]
id = "c1"
title = "Case 1"
scenario = "{c1}"

[[cases]]
id = "c2"
title = "Case 1 with actuators"
scenario = "{c2}"

[[methods]]
id = "smpc"
label = "SMPC"
tuned-on = "c1"
set = ["run.t-final-s=5.0"]
params = ["controller.smpc.v.t-s=1:3:log", "controller.smpc.q.c=5:20:log"]

[[methods]]
id = "eso"
label = "SMPC+ESO"
tuned-on = "c2"
group = "observers"
on-seeds-of = "smpc"
set = ["run.t-final-s=5.0", "observer.v.kind=eso"]
params = ["observer.v.bandwidth-rad-s=1:50:log"]
"#,
        c1 = s.join("case1-nominal.toml").display(),
        c2 = s.join("case1-actuators.toml").display(),
    );
    let m = dir.join("tuning.toml");
    std::fs::write(&m, text).unwrap();
    let out = dir.join("out");
    let r = run_study(&m, &options(&out, 2, &[])).unwrap();
    let (smpc, eso) = (&r.methods[0], &r.methods[1]);
    assert_eq!(eso.on_seeds_of.as_deref(), Some("smpc"));
    assert_eq!(smpc.on_seeds_of, None);
    for (b, o) in smpc.seeds.iter().zip(&eso.seeds) {
        assert_eq!(b.seed, o.seed);
        // the SMPC's settings are its box's keys at its best, and the observer's begin with them
        assert_eq!(b.settings.len(), 2, "{:?}", b.settings);
        assert!(b.settings[0].starts_with("controller.smpc.v.t-s="));
        assert_eq!(o.settings[..2], b.settings[..]);
        assert!(o.settings[2].starts_with("observer.v.bandwidth-rad-s="));
        // flown again with those settings, on its tuning case and on the other one
        for (ci, case) in ["case1-actuators.toml", "case1-nominal.toml"]
            .iter()
            .enumerate()
        {
            let mut over = vec![
                "run.t-final-s=5.0".to_string(),
                "observer.v.kind=eso".into(),
            ];
            over.splice(0..0, o.settings.iter().cloned());
            let st = hsv_scenario::load_scenario(&s.join(case), &over).unwrap();
            let run = hsv_scenario::runner::run_quiet(&st).unwrap();
            let f = o
                .flights
                .iter()
                .find(|f| f.case == ["c2", "c1"][ci])
                .unwrap();
            let rec = f.metrics.unwrap();
            assert_eq!(
                rec.rmse_e_v_ft_s.to_bits(),
                run.metrics.rmse_e_v_ft_s.to_bits(),
                "seed {} on {case}",
                o.seed
            );
        }
    }
    assert_ne!(smpc.seeds[0].settings, smpc.seeds[1].settings);
    // the observer alone, under --only, takes the SMPC's seeds from the folder's record
    let again = run_study(&m, &options(&out, 1, &["eso"])).unwrap();
    assert_eq!(again.methods[1].seeds, eso.seeds);
    // and without it, it says what to run first
    let e = run_study(&m, &options(&dir.join("fresh"), 1, &["eso"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("run `smpc` first"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
