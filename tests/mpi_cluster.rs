//! `mpirun -n N servopt optimize` end to end (feature `mpi`): the front and history are byte
//! for byte those of one process at any rank and thread count; a hung rank is named with its
//! generation, a dead one ends the job, and either way the checkpoint resumes under any
//! number of ranks to the same front; a rank with another scenario is refused at start-up.
//!
//! Needs OpenMPI's `mpirun` on the PATH (see docs/cluster.md); skipped, with a message, in a
//! build without the feature.

#[cfg(not(feature = "mpi"))]
#[test]
fn mpi_tests_need_the_mpi_feature() {
    println!(
        "skipped: the MPI tests need `cargo test --release --features mpi --test mpi_cluster` \
         (and an MPI library, see docs/cluster.md)"
    );
}

#[cfg(feature = "mpi")]
mod cluster {
    use std::path::Path;
    use std::process::{Child, Command, Output, Stdio};
    use std::time::{Duration, Instant};

    const BIN: &str = env!("CARGO_BIN_EXE_servopt");

    /// A small search of the paper's case: a few hundred evaluations.
    fn search(out: &Path, generations: usize, extra: &[&str]) -> Vec<String> {
        let mut args: Vec<String> = [
            "optimize",
            "--seed",
            "3",
            "--population",
            "16",
            "--generations",
            &generations.to_string(),
            "--out",
            out.to_str().expect("utf-8"),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    }

    /// `mpirun -n ranks` on the servopt binary, as CI runs it (root, 2 cores).
    fn mpirun(ranks: usize) -> Command {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-n"])
            .arg(ranks.to_string())
            .arg(BIN);
        c
    }

    fn single(args: &[String]) -> Output {
        Command::new(BIN).args(args).output().expect("servopt runs")
    }

    fn on_ranks(ranks: usize, args: &[String]) -> Output {
        mpirun(ranks)
            .args(args)
            .output()
            .expect("mpirun runs (is OpenMPI installed?)")
    }

    fn ok(o: Output) -> Output {
        assert!(
            o.status.success(),
            "{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        o
    }

    fn read(dir: &Path, file: &str) -> Vec<u8> {
        std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}/{file}: {e}", dir.display()))
    }

    fn same_outputs(a: &Path, b: &Path) {
        for file in ["front.csv", "history.csv"] {
            assert!(
                read(a, file) == read(b, file),
                "{file} differs between {} and {}",
                a.display(),
                b.display()
            );
        }
    }

    #[test]
    fn any_number_of_ranks_and_threads_finds_the_single_process_front() {
        let dir = tempfile::tempdir().expect("temp dir");
        let one = dir.path().join("one");
        ok(single(&search(&one, 6, &["--threads", "1"])));
        for (ranks, threads) in [(2, "2"), (3, "1")] {
            let out = dir.path().join(format!("{ranks}x{threads}"));
            ok(on_ranks(ranks, &search(&out, 6, &["--threads", threads])));
            same_outputs(&one, &out);
        }
    }

    /// The pids of the ranks of the job started with `marker` in its environment, by rank.
    fn ranks_of(marker: &str, ranks: usize) -> Vec<u32> {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let mut found = vec![0u32; ranks];
            for entry in std::fs::read_dir("/proc").expect("/proc").flatten() {
                let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
                    continue;
                };
                let Ok(env) = std::fs::read(entry.path().join("environ")) else {
                    continue;
                };
                let vars: Vec<String> = env
                    .split(|&b| b == 0)
                    .map(|v| String::from_utf8_lossy(v).into_owned())
                    .collect();
                let servopt = std::fs::read_link(entry.path().join("exe"))
                    .is_ok_and(|exe| exe == Path::new(BIN));
                if !servopt || !vars.iter().any(|v| v == marker) {
                    continue;
                }
                let rank = vars
                    .iter()
                    .find_map(|v| v.strip_prefix("OMPI_COMM_WORLD_RANK="))
                    .and_then(|r| r.parse::<usize>().ok());
                if let Some(r) = rank.filter(|&r| r < ranks) {
                    found[r] = pid;
                }
            }
            if found.iter().all(|&p| p != 0) {
                return found;
            }
            assert!(Instant::now() < deadline, "the ranks did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Starts a long search on 3 ranks and returns once its first checkpoint is written.
    fn start_long_run(out: &Path, marker: &str) -> (Child, Vec<u32>) {
        let args = search(out, 100_000, &["--threads", "1", "--rank-timeout", "3"]);
        let (key, value) = marker.split_once('=').expect("KEY=VALUE");
        let child = mpirun(3)
            .args(&args)
            .env(key, value)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("mpirun runs");
        let pids = ranks_of(marker, 3);
        let deadline = Instant::now() + Duration::from_secs(120);
        while !out.join("checkpoint.json").exists() {
            assert!(Instant::now() < deadline, "no checkpoint within 120 s");
            std::thread::sleep(Duration::from_millis(50));
        }
        (child, pids)
    }

    /// Waits for `child` (bounded), returning its status and its stderr.
    fn finish(child: Child, within: Duration) -> (std::process::ExitStatus, String) {
        let pid = child.id();
        let started = Instant::now();
        let waiter = std::thread::spawn(move || child.wait_with_output().expect("waits"));
        while !waiter.is_finished() {
            if started.elapsed() > within {
                // end the job started by this test, by its pid
                let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
                panic!("the job did not stop within {within:?}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let o = waiter.join().expect("joins");
        let text =
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
        (o.status, text)
    }

    fn signal(pid: u32, sig: &str) {
        let _ = Command::new("kill").arg(sig).arg(pid.to_string()).status();
    }

    fn saved_generation(dir: &Path) -> usize {
        let cp = servopt::moo::Checkpoint::load(&dir.join("checkpoint.json"))
            .expect("the checkpoint is intact");
        cp.generation
    }

    /// The run directory's front and history are those of the checkpoint's generation `g`,
    /// as a designer watching the run reads them.
    fn files_show_generation(run: &Path, g: usize) {
        let read = |name: &str| std::fs::read_to_string(run.join(name)).expect(name);
        let history = read("history.csv");
        let last = history.lines().last().expect("a row");
        assert!(last.starts_with(&format!("{g},")), "{last}");
        assert_eq!(
            history.lines().count(),
            g + 2,
            "a header and generations 0..={g}"
        );
        let front = read("front.toml");
        assert!(front.contains(&format!("\ngenerations = {g}\n")), "{front}");
        assert!(read("front.csv").lines().count() > 1);
    }

    /// Resumes `run` to `to` generations (on `ranks`, or without mpirun) and checks the
    /// outcome is that of an uninterrupted run.
    fn resumes_to_the_straight_front(dir: &Path, run: &Path, to: usize, ranks: Option<usize>) {
        let resume = ["--threads", "1", "--resume", run.to_str().expect("utf-8")];
        let args = search(run, to, &resume);
        ok(match ranks {
            Some(n) => on_ranks(n, &args),
            None => single(&args),
        });
        let straight = dir.join("straight");
        ok(single(&search(
            &straight,
            to,
            &["--threads", "1", "--force"],
        )));
        same_outputs(&straight, run);
    }

    #[test]
    fn a_hung_rank_is_named_with_its_generation_and_the_run_resumes() {
        let dir = tempfile::tempdir().expect("temp dir");
        let run = dir.path().join("run");
        let marker = format!("SERVOPT_MPI_TEST=hung-{}", std::process::id());
        let (child, pids) = start_long_run(&run, &marker);
        signal(pids[2], "-STOP");
        let (status, text) = finish(child, Duration::from_secs(60));
        signal(pids[2], "-KILL");
        assert!(!status.success(), "{text}");
        assert!(text.contains("rank 2 has not answered for 3 s"), "{text}");
        let g = saved_generation(&run);
        assert!(
            text.contains(&format!("stopped in generation {}", g + 1)),
            "{text}"
        );
        files_show_generation(&run, g);
        resumes_to_the_straight_front(dir.path(), &run, g + 3, None);
    }

    #[test]
    fn a_dead_rank_ends_the_job_and_the_run_resumes_on_other_ranks() {
        let dir = tempfile::tempdir().expect("temp dir");
        let run = dir.path().join("run");
        let marker = format!("SERVOPT_MPI_TEST=dead-{}", std::process::id());
        let (child, pids) = start_long_run(&run, &marker);
        signal(pids[1], "-KILL");
        let (status, text) = finish(child, Duration::from_secs(60));
        assert!(!status.success(), "{text}");
        // the launcher's own fault handling names the rank
        assert!(text.contains("rank 1"), "{text}");
        // rank 0 may outlive mpirun by a moment, holding the run's lock
        let gone = Instant::now() + Duration::from_secs(30);
        while Path::new(&format!("/proc/{}", pids[0])).exists() && Instant::now() < gone {
            std::thread::sleep(Duration::from_millis(50));
        }
        let g = saved_generation(&run);
        resumes_to_the_straight_front(dir.path(), &run, g + 3, Some(2));
    }

    #[test]
    fn a_rank_with_another_scenario_is_refused_at_start_up() {
        let dir = tempfile::tempdir().expect("temp dir");
        let edited = dir.path().join("edited.toml");
        let text = servopt::scenario::DEFAULT_SCENARIO_TOML.replacen(
            "max_steps_infeasible = 1000",
            "max_steps_infeasible = 2000",
            1,
        );
        assert_ne!(text, servopt::scenario::DEFAULT_SCENARIO_TOML);
        std::fs::write(&edited, text).expect("writes");
        let out = dir.path().join("run");
        let args = search(&out, 2, &["--threads", "1"]);
        let mut edited_args = args.clone();
        edited_args.insert(1, edited.to_str().expect("utf-8").to_string());
        // MPMD: rank 0 and 1 read the shipped scenario, rank 2 the edited one
        let o = Command::new("mpirun")
            .args(["--allow-run-as-root", "--oversubscribe", "-n", "2", BIN])
            .args(&args)
            .args([":", "-n", "1", BIN])
            .args(&edited_args)
            .output()
            .expect("mpirun runs");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{stderr}");
        assert!(
            stderr.contains("rank 2 built another problem than rank 0"),
            "{stderr}"
        );
        assert!(!stderr.contains("rank 1 "), "only rank 2 differs: {stderr}");
        assert!(!out.join("front.csv").exists(), "nothing is written");
    }
}
