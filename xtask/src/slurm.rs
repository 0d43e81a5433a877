//! `cargo xtask slurm-test`: the job-array recipe of `campaigns/slurm/` run end to end on a
//! one-node Slurm cluster started here (docs/campaigns.md, "Slurm job arrays").
//!
//! 1. Installs Debian's Slurm and munge (`apt-get`) when a tool is missing (needs root).
//! 2. Builds the release `hsv`. Starts a private cluster in `target/slurm-test/cluster`: its own
//!    munge key and socket, a one-node `slurm.conf` (2 CPUs, no cgroups, no accounting),
//!    `munged`, `slurmctld`, `slurmd` in the foreground as children; waits (bounded) until the
//!    node is idle. A daemon that exits or does not come up fails the test with its log's tail.
//! 3. Flies the reference: the unsharded campaign on this machine.
//! 4. Submits the 4-shard campaign through `campaigns/slurm/submit.sh`, waits (bounded), and checks
//!    the merged `flights.csv` is byte-identical to the reference.
//! 5. Into a fresh folder, submits again with shard 2 frozen mid-flight (a wrapper around `hsv`
//!    stops it with SIGSTOP the first time, so the cancel always finds it running), cancels that
//!    shard (`scancel`), cancels the merge left waiting on it, resubmits the same command, checks
//!    the other shards were skipped and the merged file is again byte-identical.
//! 6. Stops the jobs and the daemons it started, by their pids, also on failure (a `Drop` guard).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::{bench::target_dir, cargo, root, status};

/// The campaign, its size and the override that shortens its flights (Case 2's coefficient
/// window opens at 300 s; 320 s flights see 20 s of it).
const CAMPAIGN: &str = "campaigns/case2-smpc-elm.toml";
const RUNS: usize = 40;
const SHARDS: usize = 4;
const SHORTEN: &str = "run.t-final-s=320";
/// The shard cancelled mid-run.
const CANCELLED: usize = 2;
/// Ports of the private cluster (not Slurm's defaults, so a real installation does not collide).
const CTLD_PORT: u16 = 16817;
const SLURMD_PORT: u16 = 16818;

/// Debian's packages, and the tools the test needs from them.
const PACKAGES: &[&str] = &["slurmctld", "slurmd", "slurm-client", "munge"];
const TOOLS: &[&str] = &[
    "slurmctld",
    "slurmd",
    "sbatch",
    "scontrol",
    "squeue",
    "scancel",
    "sinfo",
    "munged",
    "mungekey",
    "munge",
];

/// Final job states (`scontrol show job`).
const FINAL: &[&str] = &[
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "PREEMPTED",
    "BOOT_FAIL",
    "DEADLINE",
    "OUT_OF_MEMORY",
];

fn find_tool(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/usr/bin", "/sbin", "/bin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

fn tool(name: &str) -> Result<PathBuf> {
    find_tool(name).with_context(|| format!("`{name}` not found on PATH or in /usr/sbin"))
}

/// Runs `c` with no stdin, returns its stdout; an error carries its stderr.
fn output(mut c: Command) -> Result<String> {
    let shown = format!("{c:?}");
    let o = c
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("running {shown}"))?;
    if !o.status.success() {
        bail!(
            "{shown} failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// The last `n` lines of a file (or why it could not be read).
fn tail(path: &Path, n: usize) -> String {
    match fs::read_to_string(path) {
        Ok(s) => {
            let lines: Vec<&str> = s.lines().collect();
            let from = lines.len().saturating_sub(n);
            lines[from..]
                .iter()
                .map(|l| format!("    | {l}\n"))
                .collect()
        }
        Err(e) => format!("    ({}: {e})\n", path.display()),
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .stdin(Stdio::null())
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// Installs Debian's Slurm and munge when one of the tools is missing.
fn install(log: &Path) -> Result<()> {
    let missing: Vec<&str> = TOOLS
        .iter()
        .copied()
        .filter(|t| find_tool(t).is_none())
        .collect();
    if missing.is_empty() {
        println!("packages   slurm and munge already installed");
        return Ok(());
    }
    if !is_root() {
        bail!(
            "missing {} and not root: slurm-test installs Debian's {} with apt-get and runs the \
             daemons as root (CI runs as root)",
            missing.join(", "),
            PACKAGES.join(" ")
        );
    }
    let t = Instant::now();
    println!(
        "packages   missing {}: apt-get install {}",
        missing.join(", "),
        PACKAGES.join(" ")
    );
    let logf = fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
    for args in [
        vec!["update"],
        [
            vec!["install", "-y", "--no-install-recommends"],
            PACKAGES.to_vec(),
        ]
        .concat(),
    ] {
        let st = Command::new("apt-get")
            .args(&args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdin(Stdio::null())
            .stdout(logf.try_clone()?)
            .stderr(logf.try_clone()?)
            .status()
            .context("running apt-get")?;
        if !st.success() {
            bail!(
                "apt-get {} failed ({st}); last lines of {}:\n{}",
                args.join(" "),
                log.display(),
                tail(log, 20)
            );
        }
    }
    if let Some(t) = TOOLS.iter().find(|t| find_tool(t).is_none()) {
        bail!(
            "`{t}` still missing after installing {}",
            PACKAGES.join(" ")
        );
    }
    println!("packages   installed in {:.1} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// A daemon started here, in the foreground, its stderr in `log`.
struct Daemon {
    name: &'static str,
    child: Child,
    log: PathBuf,
}

/// The private cluster: its folder (configuration, state, logs), the short folder of the munge
/// socket, and the daemons. Dropping it cancels the jobs and stops the daemons (slurmd, slurmctld,
/// munged), each by its pid, then removes the socket folder.
struct Cluster {
    dir: PathBuf,
    run: PathBuf,
    conf: PathBuf,
    daemons: Vec<Daemon>,
}

impl Cluster {
    fn command(&self, name: &str) -> Result<Command> {
        let mut c = Command::new(tool(name)?);
        c.env("SLURM_CONF", &self.conf).stdin(Stdio::null());
        Ok(c)
    }

    fn run(&self, name: &str, args: &[&str]) -> Result<String> {
        let mut c = self.command(name)?;
        c.args(args);
        output(c)
    }

    fn spawn(&mut self, name: &'static str, program: &str, args: &[&str]) -> Result<()> {
        let log = self.dir.join(format!("{name}.log"));
        let f = fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
        let child = self
            .command(program)?
            .args(args)
            .stdout(f.try_clone()?)
            .stderr(f)
            .spawn()
            .with_context(|| format!("starting {name}"))?;
        self.daemons.push(Daemon { name, child, log });
        Ok(())
    }

    /// Polls `ready` every 0.2 s until it gives a value, the daemon `name` exits, or `timeout`.
    fn wait_up<T>(
        &mut self,
        name: &str,
        timeout: Duration,
        mut ready: impl FnMut(&Cluster) -> Option<T>,
    ) -> Result<T> {
        let t = Instant::now();
        loop {
            if let Some(v) = ready(self) {
                return Ok(v);
            }
            let d = self
                .daemons
                .iter_mut()
                .find(|d| d.name == name)
                .with_context(|| format!("{name} was not started"))?;
            if let Some(st) = d.child.try_wait()? {
                bail!(
                    "{name} did not come up: it exited ({st}); last lines of {}:\n{}",
                    d.log.display(),
                    tail(&d.log, 25)
                );
            }
            if t.elapsed() > timeout {
                bail!(
                    "{name} did not come up within {} s; last lines of {}:\n{}",
                    timeout.as_secs(),
                    d.log.display(),
                    tail(&d.log, 25)
                );
            }
            sleep(Duration::from_millis(200));
        }
    }

    fn pid(&self, name: &str) -> u32 {
        self.daemons
            .iter()
            .find(|d| d.name == name)
            .map_or(0, |d| d.child.id())
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.daemons.iter().any(|d| d.name == "slurmctld") {
            // every job of this private cluster is the test's
            if let Ok(mut c) = self.command("scancel") {
                let _ = c.args(["--user", "root"]).output();
            }
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(15) {
                match self.run("squeue", &["-h", "-o", "%i"]) {
                    Ok(s) if s.trim().is_empty() => break,
                    Ok(_) => sleep(Duration::from_millis(300)),
                    Err(_) => break,
                }
            }
        }
        while let Some(mut d) = self.daemons.pop() {
            let pid = d.child.id();
            if let Ok(Some(st)) = d.child.try_wait() {
                println!(
                    "stopped    {} (pid {pid}) had already exited ({st})",
                    d.name
                );
                continue;
            }
            let _ = Command::new("kill")
                .args(["-TERM", &pid.to_string()])
                .stdin(Stdio::null())
                .stderr(Stdio::null())
                .status();
            let t = Instant::now();
            let mut stopped = false;
            while t.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(_)) = d.child.try_wait() {
                    stopped = true;
                    break;
                }
                sleep(Duration::from_millis(100));
            }
            if !stopped {
                let _ = d.child.kill();
                let _ = d.child.wait();
            }
            println!(
                "stopped    {} (pid {pid}, {})",
                d.name,
                if stopped {
                    "SIGTERM"
                } else {
                    "SIGKILL after 10 s"
                }
            );
        }
        let _ = fs::remove_dir_all(&self.run);
    }
}

fn host_name() -> Result<String> {
    let h = fs::read_to_string("/proc/sys/kernel/hostname")
        .context("reading /proc/sys/kernel/hostname")?;
    let h = h.trim().split('.').next().unwrap_or("").to_string();
    if h.is_empty() {
        bail!("empty host name in /proc/sys/kernel/hostname");
    }
    Ok(h)
}

/// The one-node `slurm.conf` of the test (docs/campaigns.md shows it).
fn slurm_conf(dir: &Path, run: &Path, host: &str) -> String {
    let (d, r) = (dir.display(), run.display());
    format!(
        "# one-node cluster of cargo xtask slurm-test: 2 CPUs, no cgroups, no accounting
ClusterName=hsvtest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort={CTLD_PORT}
SlurmdPort={SLURMD_PORT}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={r}/munge.socket
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=5
MinJobAge=600
NodeName={host} NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"
    )
}

/// Starts munged, slurmctld and slurmd with their files in `dir` and the munge socket in `run`
/// (short: a Unix socket address is at most 107 bytes); returns when the node is idle.
fn start_cluster(dir: &Path, run: &Path) -> Result<Cluster> {
    let _ = fs::remove_dir_all(dir);
    let _ = fs::remove_dir_all(run);
    for d in [
        dir.join("munge"),
        dir.join("state"),
        dir.join("spool"),
        run.to_path_buf(),
    ] {
        fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    }
    let conf = dir.join("slurm.conf");
    let host = host_name()?;
    fs::write(&conf, slurm_conf(dir, run, &host))
        .with_context(|| format!("writing {}", conf.display()))?;
    let mut cl = Cluster {
        dir: dir.to_path_buf(),
        run: run.to_path_buf(),
        conf,
        daemons: Vec::new(),
    };
    let key = dir.join("munge/munge.key");
    let socket = run.join("munge.socket");
    let (key_s, socket_s) = (key.display().to_string(), socket.display().to_string());
    let mut mk = cl.command("mungekey")?;
    mk.args(["--create", "--keyfile", &key_s]);
    output(mk).context("creating the munge key")?;

    let t = Instant::now();
    let (log, pid, seed) = (
        dir.join("munge/munged.log").display().to_string(),
        run.join("munged.pid").display().to_string(),
        dir.join("munge/munged.seed").display().to_string(),
    );
    cl.spawn(
        "munged",
        "munged",
        &[
            "--foreground",
            "--force",
            "--socket",
            &socket_s,
            "--key-file",
            &key_s,
            "--log-file",
            &log,
            "--pid-file",
            &pid,
            "--seed-file",
            &seed,
        ],
    )?;
    let munge = tool("munge")?;
    cl.wait_up("munged", Duration::from_secs(15), |_| {
        Command::new(&munge)
            .args(["-n", "-S", &socket_s])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .ok()
            .filter(|s| s.success())
    })?;
    println!(
        "daemon up  munged (pid {}): credential round trip on {socket_s}",
        cl.pid("munged")
    );

    let conf_s = cl.conf.display().to_string();
    cl.spawn("slurmctld", "slurmctld", &["-D", "-f", &conf_s])?;
    let ping = cl.wait_up("slurmctld", Duration::from_secs(30), |c| {
        c.run("scontrol", &["ping"])
            .ok()
            .filter(|s| s.contains("UP"))
    })?;
    println!(
        "daemon up  slurmctld (pid {}): {}",
        cl.pid("slurmctld"),
        ping.trim()
    );

    cl.spawn("slurmd", "slurmd", &["-D", "-f", &conf_s])?;
    let node = cl.wait_up("slurmd", Duration::from_secs(60), |c| {
        c.run("sinfo", &["-h", "-N", "-o", "%N %T %c"])
            .ok()
            .filter(|s| s.split_whitespace().nth(1) == Some("idle"))
    })?;
    println!(
        "daemon up  slurmd (pid {}): node {} (name, state, CPUs), {:.1} s after start",
        cl.pid("slurmd"),
        node.trim(),
        t.elapsed().as_secs_f64()
    );
    println!("config     {}", cl.conf.display());
    Ok(cl)
}

/// One record of `scontrol -o show job`.
#[derive(Debug, Clone)]
struct Job {
    id: String,
    task: Option<String>,
    state: String,
    reason: String,
    exit: String,
}

fn jobs(cl: &Cluster, id: &str) -> Result<Vec<Job>> {
    let s = cl.run("scontrol", &["-o", "show", "job", id])?;
    Ok(s.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let field = |k: &str| {
                l.split_whitespace()
                    .find_map(|w| w.strip_prefix(k).and_then(|r| r.strip_prefix('=')))
                    .unwrap_or("")
                    .to_string()
            };
            Job {
                id: field("JobId"),
                task: Some(field("ArrayTaskId")).filter(|t| !t.is_empty()),
                state: field("JobState"),
                reason: field("Reason"),
                exit: field("ExitCode"),
            }
        })
        .collect())
}

/// Shards and merge in one line: `shard 0 COMPLETED, …, merge PENDING (Dependency)`.
fn describe(array: &[Job], merge: &[Job]) -> String {
    let mut a: Vec<&Job> = array.iter().collect();
    a.sort_by_key(|j| {
        j.task
            .as_deref()
            .and_then(|t| t.parse::<usize>().ok())
            .unwrap_or(usize::MAX)
    });
    let mut s = String::new();
    for j in a.iter().copied().chain(merge) {
        if !s.is_empty() {
            s.push_str(", ");
        }
        match &j.task {
            Some(t) => {
                let _ = write!(s, "shard {t} {}", j.state);
            }
            None => {
                let _ = write!(s, "merge {}", j.state);
            }
        }
        if j.state == "PENDING" && j.reason != "None" {
            let _ = write!(s, " ({})", j.reason);
        }
    }
    s
}

/// Polls the array and the merge job every 0.5 s, printing their states when they change, until
/// `done` says so or `timeout`. Returns the last states.
fn watch(
    cl: &Cluster,
    array_id: &str,
    merge_id: &str,
    timeout: Duration,
    mut done: impl FnMut(&[Job], &[Job]) -> bool,
) -> Result<(Vec<Job>, Vec<Job>)> {
    let t = Instant::now();
    let mut last = String::new();
    loop {
        let (a, m) = (jobs(cl, array_id)?, jobs(cl, merge_id)?);
        let line = describe(&a, &m);
        if line != last {
            println!("  {:5.1} s  {line}", t.elapsed().as_secs_f64());
            last = line;
        }
        if done(&a, &m) {
            return Ok((a, m));
        }
        if t.elapsed() > timeout {
            bail!(
                "jobs {array_id} and {merge_id} not done within {} s: {last}",
                timeout.as_secs()
            );
        }
        sleep(Duration::from_millis(500));
    }
}

fn is_final(j: &Job) -> bool {
    FINAL.contains(&j.state.as_str())
}

/// Every shard of the array is a task of its own, in a final state.
fn array_final(a: &[Job]) -> bool {
    a.len() == SHARDS
        && a.iter().all(|j| {
            is_final(j)
                && j.task
                    .as_deref()
                    .is_some_and(|t| t.parse::<usize>().is_ok())
        })
}

/// Submits the campaign through `campaigns/slurm/submit.sh`; returns (array job, merge job).
fn submit(cl: &Cluster, out: &Path, hsv_bin: &Path) -> Result<(String, String)> {
    let mut c = cl.command("bash")?;
    c.arg(root().join("campaigns/slurm/submit.sh"))
        .args(["--set", SHORTEN])
        .current_dir(root())
        .env("HSV_CAMPAIGN", CAMPAIGN)
        .env("HSV_RUNS", RUNS.to_string())
        .env("HSV_SHARDS", SHARDS.to_string())
        .env("HSV_CPUS", "1")
        .env("HSV_OUT", out)
        .env("HSV_BIN", hsv_bin);
    let s = output(c).context("submitting through campaigns/slurm/submit.sh")?;
    let get = |k: &str| {
        s.lines()
            .find_map(|l| l.strip_prefix(k))
            .map(str::to_string)
            .with_context(|| format!("submit.sh printed no {k}…: {s}"))
    };
    let (a, m) = (get("array_job=")?, get("merge_job=")?);
    println!(
        "submitted  array job {a} (shards 0-{}), merge job {m} (afterok:{a})",
        SHARDS - 1
    );
    Ok((a, m))
}

/// Fails with the task's log when a job did not complete.
fn require_completed(jobs: &[Job], out: &Path, array_id: &str) -> Result<()> {
    for j in jobs {
        if j.state != "COMPLETED" {
            let log = match &j.task {
                Some(t) => out.join(format!("logs/shard-{t}.job-{array_id}.out")),
                None => out.join(format!("logs/merge.job-{}.out", j.id)),
            };
            bail!(
                "job {} ({}) ended {} (exit {}); last lines of {}:\n{}",
                j.id,
                j.task
                    .as_ref()
                    .map_or("merge".to_string(), |t| format!("shard {t}")),
                j.state,
                j.exit,
                log.display(),
                tail(&log, 20)
            );
        }
    }
    Ok(())
}

/// Byte comparison of the merged flights.csv with the reference.
fn compare(merged: &Path, reference: &Path, what: &str) -> Result<()> {
    let a = fs::read(merged).with_context(|| format!("reading {}", merged.display()))?;
    let b = fs::read(reference).with_context(|| format!("reading {}", reference.display()))?;
    if a != b {
        let (la, lb) = (String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
        let line = la
            .lines()
            .zip(lb.lines())
            .position(|(x, y)| x != y)
            .map_or("(one file is a prefix of the other)".to_string(), |i| {
                format!("first difference at line {}", i + 1)
            });
        bail!(
            "{what}: {} ({} bytes) differs from the unsharded {} ({} bytes): {line}",
            merged.display(),
            a.len(),
            reference.display(),
            b.len()
        );
    }
    let rows = a.iter().filter(|&&c| c == b'\n').count().saturating_sub(1);
    println!(
        "identical  {what}: {} == {} ({} bytes, header + {rows} rows)",
        merged.display(),
        reference.display(),
        a.len()
    );
    Ok(())
}

/// A process `pid` exists and is not a zombie.
fn alive(pid: &str) -> bool {
    fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, rest)| rest.trim_start().starts_with('Z'))
        })
        .is_some_and(|zombie| !zombie)
}

/// The test hook: the first call for shard CANCELLED freezes `hsv` mid-flight (SIGSTOP) and marks
/// it, so the cancel always finds the shard running; every other call is the real `hsv`.
fn freezing_wrapper(dir: &Path, hsv_bin: &Path) -> Result<(PathBuf, PathBuf)> {
    let wrapper = dir.join("hsv-freeze-shard");
    let frozen = dir.join("frozen");
    let script = format!(
        r#"#!/usr/bin/env bash
# test hook of cargo xtask slurm-test: freezes the first run of shard {CANCELLED}/{SHARDS} mid-flight
set -euo pipefail
real='{hsv}'
mark='{frozen}'
if [[ " $* " == *" --shard {CANCELLED}/{SHARDS} "* && ! -e $mark ]]; then
    "$real" "$@" &
    pid=$!
    sleep 0.5
    kill -STOP "$pid"
    echo "$pid" >"$mark"
    wait "$pid"
    exit $?
fi
exec "$real" "$@"
"#,
        hsv = hsv_bin.display(),
        frozen = frozen.display()
    );
    fs::write(&wrapper, script).with_context(|| format!("writing {}", wrapper.display()))?;
    let mut c = Command::new("chmod");
    c.arg("+x").arg(&wrapper);
    output(c)?;
    Ok((wrapper, frozen))
}

/// How long the test waits for the jobs of one submission.
const LIMIT: Duration = Duration::from_secs(300);

/// `cargo xtask slurm-test`.
pub fn slurm_test(args: &[String]) -> Result<()> {
    if let Some(a) = args.first() {
        bail!("slurm-test takes no arguments, found `{a}`");
    }
    let t0 = Instant::now();
    let work = target_dir().join("slurm-test");
    let _ = fs::remove_dir_all(&work);
    fs::create_dir_all(&work).with_context(|| format!("creating {}", work.display()))?;
    install(&work.join("apt.log"))?;
    let mut v = Command::new(tool("slurmctld")?);
    v.arg("-V");
    println!("version    {}", output(v)?.trim());

    let hsv_bin = build_hsv()?;

    let cl = start_cluster(
        &work.join("cluster"),
        &std::env::temp_dir().join(format!("hsv-slurm-{}", std::process::id())),
    )?;

    let reference = work.join("unsharded");
    fly_reference(&hsv_bin, &reference)?;
    let reference_csv = reference.join("flights.csv");

    // 1. the whole campaign
    whole_campaign(&cl, &work, &hsv_bin, &reference_csv)?;

    // 2. one shard cancelled mid-run, then the array resubmitted
    cancelled_and_resubmitted(&cl, &work, &hsv_bin, &reference_csv)?;
    drop(cl);
    println!("slurm-test passed in {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// Builds the release `hsv`: its path.
fn build_hsv() -> Result<PathBuf> {
    let mut b = cargo();
    b.args([
        "build",
        "--quiet",
        "--release",
        "-p",
        "hsv-cli",
        "--bin",
        "hsv",
    ]);
    status(b)?;
    Ok(target_dir().join("release/hsv"))
}

/// Flies the reference: the unsharded campaign on this machine, into `reference`.
fn fly_reference(hsv_bin: &Path, reference: &Path) -> Result<()> {
    let t = Instant::now();
    let mut r = Command::new(hsv_bin);
    r.current_dir(root())
        .args([
            "campaign",
            CAMPAIGN,
            "--runs",
            &RUNS.to_string(),
            "--jobs",
            "2",
            "--out",
        ])
        .arg(reference)
        .args(["--set", SHORTEN]);
    output(r).context("the unsharded reference run")?;
    println!(
        "reference  {CAMPAIGN} --runs {RUNS} --set {SHORTEN}, unsharded, 2 threads: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The whole campaign in shards, then the merge: its `flights.csv` identical to the reference's.
fn whole_campaign(cl: &Cluster, work: &Path, hsv_bin: &Path, reference_csv: &Path) -> Result<()> {
    println!("== {SHARDS} shards, then the merge");
    let out_a = work.join("sharded");
    let t = Instant::now();
    let (a, m) = submit(cl, &out_a, hsv_bin)?;
    let (ja, jm) = watch(cl, &a, &m, LIMIT, |ja, jm| {
        (array_final(ja) && jm.iter().all(is_final))
            || jm.iter().any(|j| j.reason.contains("Never"))
    })?;
    require_completed(&ja, &out_a, &a)?;
    require_completed(&jm, &out_a, &a)?;
    println!("finished   in {:.1} s", t.elapsed().as_secs_f64());
    compare(
        &out_a.join("all/flights.csv"),
        reference_csv,
        "merged, 4 shards",
    )
}

/// Whether `j` is the task of the shard cancelled mid-run.
fn is_cancelled(j: &Job) -> bool {
    let task = CANCELLED.to_string();
    j.task.as_deref() == Some(task.as_str())
}

/// One shard frozen mid-run and cancelled, the merge waiting on it cancelled, the same command
/// resubmitted: the other shards skipped, the merged `flights.csv` identical to the reference's.
fn cancelled_and_resubmitted(
    cl: &Cluster,
    work: &Path,
    hsv_bin: &Path,
    reference_csv: &Path,
) -> Result<()> {
    println!("== shard {CANCELLED} cancelled mid-run, the array resubmitted");
    let out_b = work.join("cancelled");
    let (wrapper, frozen) = freezing_wrapper(work, hsv_bin)?;
    let t = Instant::now();
    let (a, m) = submit(cl, &out_b, &wrapper)?;
    let pid = cancel_frozen_shard(cl, &out_b, &frozen, &a, &m)?;
    let (ja, jm) = watch(cl, &a, &m, LIMIT, |ja, jm| {
        array_final(ja) && jm.iter().any(|j| is_final(j) || j.reason.contains("Never"))
    })?;
    for j in &ja {
        let want = if is_cancelled(j) {
            "CANCELLED"
        } else {
            "COMPLETED"
        };
        if j.state != want {
            require_completed(std::slice::from_ref(j), &out_b, &a)?;
            bail!("shard {:?}: {} where {want} was expected", j.task, j.state);
        }
    }
    if out_b.join(format!("shard-{CANCELLED}")).exists() || out_b.join("all").exists() {
        bail!(
            "the cancelled shard left {}/shard-{CANCELLED} or a merge behind",
            out_b.display()
        );
    }
    let pid = pid.trim();
    if alive(pid) {
        bail!("the cancelled shard's hsv (pid {pid}) is still running");
    }
    println!(
        "cancelled  shard {CANCELLED}: its hsv (pid {pid}) is gone, no shard-{CANCELLED} folder, no merge; \
         scancel {m} (the merge waiting on it)"
    );
    if jm.iter().any(|j| !is_final(j)) {
        cl.run("scancel", &[&m])?;
    }
    resubmit(cl, &out_b, &wrapper)?;
    println!(
        "finished   in {:.1} s (both submissions)",
        t.elapsed().as_secs_f64()
    );
    compare(
        &out_b.join("all/flights.csv"),
        reference_csv,
        "merged after the cancelled shard was resubmitted",
    )
}

/// Waits until the cancelled shard of array `a` (merge `m`, outputs in `out_b`) is frozen
/// mid-flight (its hsv's pid written to `frozen`), checks it has no outputs yet and cancels it:
/// the pid as written.
fn cancel_frozen_shard(
    cl: &Cluster,
    out_b: &Path,
    frozen: &Path,
    a: &str,
    m: &str,
) -> Result<String> {
    let (ja, _) = watch(cl, a, m, LIMIT, |ja, _| {
        ja.iter()
            .any(|j| is_cancelled(j) && (is_final(j) || (j.state == "RUNNING" && frozen.exists())))
    })?;
    if let Some(j) = ja.iter().find(|j| is_cancelled(j) && j.state != "RUNNING") {
        bail!(
            "shard {CANCELLED} ended {} before it could be frozen; last lines of its log:\n{}",
            j.state,
            tail(
                &out_b.join(format!("logs/shard-{CANCELLED}.job-{a}.out")),
                20
            )
        );
    }
    let pid = fs::read_to_string(frozen).unwrap_or_default();
    // hsv writes its outputs only when every flight is done: none yet means it was mid-run
    let finished = fs::read_dir(out_b)
        .with_context(|| format!("reading {}", out_b.display()))?
        .flatten()
        .any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!(".shard-{CANCELLED}.partial."))
                && e.path().join("flights.csv").exists()
        });
    if finished {
        bail!("shard {CANCELLED}'s hsv had finished its flights before it was frozen");
    }
    println!(
        "running    shard {CANCELLED}: hsv (pid {}) frozen mid-flight, no outputs yet; scancel {a}_{CANCELLED}",
        pid.trim()
    );
    cl.run("scancel", &[&format!("{a}_{CANCELLED}")])?;
    Ok(pid)
}

/// Submits the campaign again into `out_b` (through `wrapper`): every job completes, the
/// cancelled shard re-runs and the others are skipped.
fn resubmit(cl: &Cluster, out_b: &Path, wrapper: &Path) -> Result<()> {
    let (a2, m2) = submit(cl, out_b, wrapper)?;
    let (ja, jm) = watch(cl, &a2, &m2, LIMIT, |ja, jm| {
        (array_final(ja) && jm.iter().all(is_final))
            || jm.iter().any(|j| j.reason.contains("Never"))
    })?;
    require_completed(&ja, out_b, &a2)?;
    require_completed(&jm, out_b, &a2)?;
    for i in 0..SHARDS {
        let log = out_b.join(format!("logs/shard-{i}.job-{a2}.out"));
        let text =
            fs::read_to_string(&log).with_context(|| format!("reading {}", log.display()))?;
        let skipped = text.contains("skipped");
        if skipped == (i == CANCELLED) {
            bail!(
                "resubmission: shard {i} was {} (log {}):\n{}",
                if skipped { "skipped" } else { "re-run" },
                log.display(),
                tail(&log, 10)
            );
        }
        println!(
            "resubmit   shard {i}: {}",
            if skipped {
                "complete outputs, skipped"
            } else {
                "re-run"
            }
        );
    }
    Ok(())
}
