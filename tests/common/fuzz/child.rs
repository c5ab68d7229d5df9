//! One `voxpack` command run as the fuzzer runs it: a child process under
//! an address-space limit (`prlimit --as`, util-linux), its peak memory
//! measured by GNU time (`/usr/bin/time -f %M`), killed with its process
//! group past a wall-clock limit, and its end sorted into a [`Verdict`]:
//! an answer (exit codes 0 to 3, an error on one line), or a failure.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The limits of one child.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Wall-clock seconds before it is killed and called a hang.
    pub seconds: u64,
    /// Its address space in bytes (`prlimit --as`): an allocation past it
    /// fails, so a command that does not check memory first aborts.
    pub address_space: u64,
}

/// How a child ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// A documented exit code: 0 (done), 1 (an error), 2 (a usage error),
    /// 3 (box full).
    Exit(i32),
    /// Exit code 101 or "panicked at" on stderr.
    Panic,
    /// "memory allocation of N bytes failed": memory past the limit.
    Memory,
    /// Killed by a signal it did not get from the fuzzer (an abort).
    Signal(i32),
    /// Still running at the time limit.
    Hang,
    /// Exit code 1 with an error of more lines than one (notes aside):
    /// the README promises one line naming the problem.
    LongError(usize),
    /// Any other exit code.
    Other(i32),
}

impl Verdict {
    /// Whether this is a failure of voxpack (not a refusal of bad input).
    pub fn failed(&self) -> bool {
        !matches!(self, Verdict::Exit(0..=3))
    }

    /// Whether the input was accepted (done, or stopped with the box full).
    pub fn accepted(&self) -> bool {
        matches!(self, Verdict::Exit(0 | 3))
    }
}

/// A finished child: how it ended, its peak resident memory, what it
/// said on stderr.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub verdict: Verdict,
    pub peak_kib: Option<u64>,
    pub stderr: String,
}

/// The tools a child runs under; the message says how to get them.
pub fn check_tools() {
    let found = |p: &str| {
        Command::new(p)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok()
    };
    assert!(
        found("prlimit") && found("/usr/bin/time"),
        "the fuzzer needs prlimit (util-linux) and GNU time at /usr/bin/time: \
         apt-get install util-linux time"
    );
}

/// Runs `voxpack args` in `dir` under `limits`; stdout is dropped, stderr
/// and the peak memory go to files in `dir`.
pub fn run(bin: &str, args: &[&str], dir: &Path, limits: Limits) -> Outcome {
    let err_path = dir.join("stderr.txt");
    let peak_path = dir.join("peak.txt");
    let _ = std::fs::remove_file(&peak_path);
    let mut child = Command::new("prlimit")
        .arg(format!("--as={}", limits.address_space))
        .arg("--")
        .arg("/usr/bin/time")
        .args(["-f", "%M", "-o"])
        .arg(&peak_path)
        .arg(bin)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        // Its own process group, so that a kill reaches voxpack under time.
        .process_group(0)
        .spawn()
        .expect("start prlimit");
    let deadline = Instant::now() + Duration::from_secs(limits.seconds);
    let mut hung = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if Instant::now() > deadline {
            hung = true;
            let group = format!("-{}", child.id());
            let _ = Command::new("kill").args(["-KILL", "--", &group]).status();
            break child.wait().expect("wait");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = read_start(&err_path);
    let peak = std::fs::read_to_string(&peak_path).unwrap_or_default();
    let peak_kib = peak.lines().last().and_then(|l| l.trim().parse().ok());
    let signal = peak
        .lines()
        .find_map(|l| l.strip_prefix("Command terminated by signal "))
        .and_then(|n| n.trim().parse().ok())
        .or(status.signal());
    let verdict = if hung {
        Verdict::Hang
    } else if stderr.contains("memory allocation of") {
        Verdict::Memory
    } else if stderr.contains("panicked at") || status.code() == Some(101) {
        Verdict::Panic
    } else if let Some(sig) = signal {
        Verdict::Signal(sig)
    } else {
        let lines = stderr.lines().filter(|l| !l.starts_with("note: ")).count();
        match status.code() {
            Some(1) if lines > 1 => Verdict::LongError(lines),
            Some(c @ 0..=3) => Verdict::Exit(c),
            Some(c) => Verdict::Other(c),
            None => Verdict::Other(-1),
        }
    };
    Outcome {
        verdict,
        peak_kib,
        stderr,
    }
}

/// The first 64 KiB of a file as text (a long error stays readable).
fn read_start(path: &Path) -> String {
    let mut bytes = std::fs::read(path).unwrap_or_default();
    bytes.truncate(64 << 10);
    String::from_utf8_lossy(&bytes).into_owned()
}
