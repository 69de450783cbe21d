//! Files named from outside (maps, trees, configs, recordings, images, scores' inputs),
//! read with bounds. Only regular files are read: a FIFO given as a map blocks forever
//! in `open`, and `/dev/zero` never ends, so both are refused before they are opened.
//! Sizes are checked against the file's length and again while reading (a file that grows,
//! or a `/proc` file whose length says 0), so nothing allocates past its bound.
//!
//! The errors are `std::io::Error`s (kind `InvalidInput`), so every caller keeps the error
//! type it already had for a file it cannot read.

use std::io::{BufRead, Read};
use std::path::Path;

/// Largest text file read whole: a floor plan, a behaviour tree, an answer book, a
/// scores' input (a real building's GeoJSON is a few megabytes; imported campuses tens).
pub const MAX_TEXT_FILE_BYTES: u64 = 256 * 1024 * 1024;
/// Largest settings file (TOML config, prompt, robot state): a few kilobytes in practice.
pub const MAX_SETTINGS_FILE_BYTES: u64 = 1024 * 1024;
/// Largest image file decoded (a camera frame or a sign crop is well under this).
pub const MAX_IMAGE_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// Longest line of a JSON-lines file (one recorded call or event).
pub const MAX_LINE_BYTES: usize = 16 * 1024 * 1024;

fn invalid(message: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, message)
}

/// What a path is when it is not a regular file (for the message), or `None` when it is.
fn not_a_file(metadata: &std::fs::Metadata) -> Option<&'static str> {
    let t = metadata.file_type();
    if t.is_file() {
        return None;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO");
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("a device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some(if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    })
}

/// Opens `path` for reading if it is a regular file of at most `max_bytes`.
pub fn open(path: &Path, max_bytes: u64) -> std::io::Result<std::fs::File> {
    let metadata = std::fs::metadata(path)?;
    if let Some(what) = not_a_file(&metadata) {
        return Err(invalid(format!(
            "is {what}, not a regular file; give a file"
        )));
    }
    if metadata.len() > max_bytes {
        return Err(invalid(format!(
            "is {} bytes, more than the {max_bytes} this input may be",
            metadata.len()
        )));
    }
    std::fs::File::open(path)
}

/// The bytes of a regular file of at most `max_bytes`.
pub fn read(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let file = open(path, max_bytes)?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(invalid(format!(
            "grew past the {max_bytes} bytes this input may be while it was read"
        )));
    }
    Ok(bytes)
}

/// The text of a regular UTF-8 file of at most `max_bytes`.
pub fn read_to_string(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    String::from_utf8(read(path, max_bytes)?)
        .map_err(|e| invalid(format!("is not UTF-8 text ({e})")))
}

/// The next line of `input` (without its `\n` or `\r\n`), `None` at the end; a line
/// longer than `max_bytes` is an error instead of an allocation without end (`/dev/zero`
/// is one endless line).
pub fn read_line(input: &mut impl BufRead, max_bytes: usize) -> std::io::Result<Option<String>> {
    Ok(read_line_ended(input, max_bytes)?.map(|(line, _)| line))
}

/// [`read_line`], and whether the line ended with a newline (a file cut by a hard kill
/// ends with a line that did not).
pub fn read_line_ended(
    input: &mut impl BufRead,
    max_bytes: usize,
) -> std::io::Result<Option<(String, bool)>> {
    let mut bytes = Vec::new();
    let limit = u64::try_from(max_bytes)
        .unwrap_or(u64::MAX)
        .saturating_add(1);
    let n = input.by_ref().take(limit).read_until(b'\n', &mut bytes)?;
    if n == 0 {
        return Ok(None);
    }
    let ended = bytes.last() == Some(&b'\n');
    if ended {
        bytes.pop();
        if bytes.last() == Some(&b'\r') {
            bytes.pop();
        }
    } else if bytes.len() > max_bytes {
        return Err(invalid(format!("a line longer than {max_bytes} bytes")));
    }
    String::from_utf8(bytes)
        .map(|line| Some((line, ended)))
        .map_err(|e| invalid(format!("a line that is not UTF-8 ({e})")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_fifo_a_device_and_a_directory_are_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("map.geojson");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_to_string(&fifo, MAX_TEXT_FILE_BYTES).unwrap_err();
            assert!(e.to_string().contains("a FIFO"), "{e}");
        }
        let e = read(Path::new("/dev/zero"), 10).unwrap_err();
        assert!(e.to_string().contains("a device"), "{e}");
        let e = read(dir.path(), 10).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
    }

    #[test]
    fn sizes_are_bounded_by_length_and_while_reading() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("t.json");
        std::fs::write(&file, "12345").unwrap();
        assert_eq!(read_to_string(&file, 5).unwrap(), "12345");
        let e = read_to_string(&file, 4).unwrap_err();
        assert!(e.to_string().contains("5 bytes, more than the 4"), "{e}");
        std::fs::write(&file, [0xff, 0xfe]).unwrap();
        assert!(read_to_string(&file, 10)
            .unwrap_err()
            .to_string()
            .contains("UTF-8"));
    }

    #[test]
    fn an_endless_line_is_refused_at_its_bound() {
        let mut zeros = std::io::BufReader::new(std::io::repeat(0).take(1 << 20));
        let e = read_line(&mut zeros, 1000).unwrap_err();
        assert!(e.to_string().contains("longer than 1000"), "{e}");
    }

    proptest! {
        /// Lines come back as `lines()` gives them, whatever the input, while within bounds.
        #[test]
        fn lines_match_the_standard_reader(text in "[a-z\r\n]{0,200}") {
            let mut input = std::io::Cursor::new(text.as_bytes());
            let mut ours = Vec::new();
            while let Some(line) = read_line(&mut input, 1000).unwrap() {
                ours.push(line);
            }
            let std_lines: Vec<String> = text.lines().map(String::from).collect();
            prop_assert_eq!(ours, std_lines);
        }
    }
}
