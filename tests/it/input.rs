//! Capped reading of input files (`peri::cli::input`).

use peri::cli::CliError;
use peri::cli::input::{LineNumbers, MAX_INPUT_BYTES, read_text};
use std::path::Path;

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("peri-input-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn input_error(r: Result<String, CliError>) -> String {
    match r {
        Err(e @ CliError::Input(_)) => {
            assert_eq!(e.exit_code(), 2);
            e.to_string()
        }
        other => panic!("expected bad input, got {other:?}"),
    }
}

#[test]
fn files_up_to_the_limit_are_read_and_larger_ones_refused() {
    let path = temp("limit.txt");
    let mut text = "x".repeat(MAX_INPUT_BYTES as usize - 1);
    text.push('\n');
    std::fs::write(&path, &text).unwrap();
    assert_eq!(
        read_text("--f", &path).unwrap().len() as u64,
        MAX_INPUT_BYTES
    );
    text.push('y');
    std::fs::write(&path, &text).unwrap();
    let e = input_error(read_text("--f", &path));
    assert!(
        e.contains("--f") && e.contains("limit.txt") && e.contains("16 MiB"),
        "{e}"
    );
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn endless_devices_stop_at_the_limit() {
    let e = input_error(read_text("--measurements", Path::new("/dev/zero")));
    assert!(
        e.contains("--measurements /dev/zero") && e.contains("16 MiB"),
        "{e}"
    );
}

#[test]
fn bad_files_name_the_flag_path_and_reason() {
    let dir = std::env::temp_dir();
    let e = input_error(read_text("--params", &dir));
    assert!(e.contains("--params") && e.contains("directory"), "{e}");
    let e = input_error(read_text("--params", Path::new("/nonexistent/p.toml")));
    assert!(
        e.contains("--params /nonexistent/p.toml") && e.contains("no such file"),
        "{e}"
    );
    let path = temp("bad-utf8.txt");
    std::fs::write(&path, b"ok\r\nstill ok\rnot \xff ok\n").unwrap();
    let e = input_error(read_text("--params", &path));
    assert!(
        e.contains("not UTF-8") && e.contains("0xff") && e.contains("line 3"),
        "{e}"
    );
    std::fs::write(&path, "héllo\n").unwrap();
    assert_eq!(read_text("--params", &path).unwrap(), "héllo\n");
}

#[test]
fn line_numbers_count_lf_crlf_and_cr() {
    let text = b"a\nb\r\nc\rd\r\r\ne";
    let mut lines = LineNumbers::new(text);
    let expect = [
        (0, 1),
        (2, 2),
        (3, 2),
        (4, 2),
        (5, 3),
        (7, 4),
        (8, 4),
        (9, 5),
        (10, 5),
        (11, 6),
        (99, 6),
    ];
    for (offset, line) in expect {
        assert_eq!(lines.line_of(offset), line, "offset {offset}");
    }
    // Asked out of order, too.
    assert_eq!(lines.line_of(2), 2);
}
