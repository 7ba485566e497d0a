//! The main job's command line on bad or doubtful input: one clear line per error and a non-zero
//! exit, no panic, memory bounded, a warning where the table cannot mean what it says, quiet on a
//! closed pipe. Runs the built `halfcar` on the FMUs `cargo build --release` packaged into fmu/.

use std::io::{BufRead, BufReader};
use std::process::{Command, Output, Stdio};

fn halfcar(args: &[&str]) -> Output {
    let out = std::env::temp_dir().join(format!("halfcar-cli-{}", std::process::id()));
    Command::new(env!("CARGO_BIN_EXE_halfcar"))
        .args(["--fmu-dir", concat!(env!("CARGO_MANIFEST_DIR"), "/fmu"), "--out"])
        .arg(&out)
        .args(["--no-plots", "--jobs", "1"])
        .args(args)
        .output()
        .expect("run halfcar")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// One line on stderr, naming `what`, nothing on stdout, exit status 1 or 2.
fn assert_one_line_error(args: &[&str], what: &str) {
    let output = halfcar(args);
    let text = stderr(&output);
    assert!(matches!(output.status.code(), Some(1 | 2)), "{args:?}: {:?} {text}", output.status);
    assert_eq!(text.lines().count(), 1, "{args:?}: {text}");
    assert!(text.starts_with("halfcar: ") && text.contains(what), "{args:?}: {text}");
    assert!(output.stdout.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&output.stdout));
}

#[test]
fn bad_options_give_one_line_and_a_failing_exit() {
    assert_one_line_error(&["--speed", "0"], "speed = 0 m/s is out of range [0.1, 100]");
    assert_one_line_error(&["--bump-height", "nan"], "'nan' is not a number");
    assert_one_line_error(&["--end", "2", "--bogus"], "unknown option --bogus");
    assert_one_line_error(&["--bogus", "1"], "unknown option --bogus");
    assert_one_line_error(&["--end"], "--end needs a value");
    // 1e9 s at the smallest default step (1e-4 s) would keep 1e13 values of |x_b|.
    assert_one_line_error(&["--end", "1e9"], "communication steps per run: at most 2e7");
    assert_one_line_error(&["--end", "2e3", "--record", "1e-4", "--controllers", "none"], "raise --record");
}

#[test]
fn every_option_the_help_lists_with_a_value_is_known() {
    let help = String::from_utf8_lossy(&halfcar(&["--help"]).stdout).into_owned();
    // "  --step SECONDS   ...": an option and the name of its value (upper case)
    let valued: Vec<&str> = help
        .lines()
        .filter_map(|line| {
            let mut words = line.split_whitespace();
            let (flag, value) = (words.next()?, words.next()?);
            let is_value = value.chars().any(|c| c.is_ascii_uppercase()) && !value.chars().any(|c| c.is_lowercase());
            (flag.starts_with("--") && is_value).then_some(flag)
        })
        .collect();
    assert!(valued.len() >= 20, "{valued:?}");
    for flag in valued {
        assert_one_line_error(&[flag], &format!("{flag} needs a value"));
    }
}

#[test]
fn a_table_that_cannot_mean_what_it_says_is_announced() {
    // The run ends before the bump.
    let output = halfcar(&["--controllers", "none", "--end", "2"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stderr(&output).contains("warning: the front wheel meets the bump at t = 3 s, at or after --end 2 s"));
    // A step of 0.5 s over a bump a wheel crosses in 0.03 s: warned, and no conclusion drawn from it.
    let output = halfcar(&["--controllers", "none", "--step", "0.5", "--end", "6"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stderr(&output).contains("the bump is undersampled"), "{}", stderr(&output));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(!stdout.contains("approximately 7 cm"), "{stdout}");
    // At the default step the same run warns of nothing and draws the paper's comparison.
    let output = halfcar(&["--controllers", "none", "--end", "6"]);
    assert!(stderr(&output).is_empty(), "{}", stderr(&output));
    assert!(String::from_utf8_lossy(&output.stdout).contains("approximately 7 cm"));
}

#[test]
fn a_closed_pipe_ends_the_job_quietly() {
    let out = std::env::temp_dir().join(format!("halfcar-pipe-{}", std::process::id()));
    let mut child = Command::new(env!("CARGO_BIN_EXE_halfcar"))
        .args(["--fmu-dir", concat!(env!("CARGO_MANIFEST_DIR"), "/fmu"), "--out"])
        .arg(&out)
        .args(["--no-plots", "--controllers", "none"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run halfcar");
    // `| head -2`: read two lines, close the pipe.
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    assert!(lines.next().is_some() && lines.next().is_some());
    drop(lines);
    let output = child.wait_with_output().unwrap();
    let text = stderr(&output);
    assert!(!text.contains("panicked") && output.status.code() != Some(101), "{:?} {text}", output.status);
}
