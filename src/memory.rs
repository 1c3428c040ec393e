//! How much memory the program may take, so that a size that cannot fit is
//! refused with a clear error before anything is allocated, instead of an
//! allocation failure that aborts the process.

use std::sync::OnceLock;

use crate::error::{Error, Result};

static LIMIT: OnceLock<u64> = OnceLock::new();

/// Caps the memory the checks allow (the CLI's `--max-memory`); the first
/// call wins.
pub fn set_limit(bytes: u64) {
    let _ = LIMIT.set(bytes);
}

/// The cap, else what the OS reports free for new allocations (Linux:
/// MemAvailable), else None (no check).
pub fn limit() -> Option<(u64, &'static str)> {
    if let Some(&bytes) = LIMIT.get() {
        return Some((bytes, "--max-memory"));
    }
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some((kib * 1024, "available"))
}

/// The process's peak resident memory so far (Linux: VmHWM), else None.
pub fn peak() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// `bytes` as "86.0 GB".
pub fn show(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.1} MB", b as f64 / (1u64 << 20) as f64),
        b => format!("{:.1} kB", b as f64 / 1024.0),
    }
}

/// Parses "512M", "24G", "1000000" (bytes; K, M, G, T are powers of 1024).
pub fn parse(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let (digits, unit) = match t.find(|c: char| !c.is_ascii_digit() && c != '.') {
        Some(i) => t.split_at(i),
        None => (t, ""),
    };
    let scale: u64 = match unit.trim().to_ascii_uppercase().trim_end_matches('B') {
        "" => 1,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        "T" => 1 << 40,
        _ => return Err(format!("{text:?}: a size such as 512M or 24G")),
    };
    let value: f64 = digits
        .parse()
        .map_err(|_| format!("{text:?}: a size such as 512M or 24G"))?;
    Ok((value * scale as f64) as u64)
}

/// An error unless `bytes` fit under the limit; `what` says what needs them
/// and `largest` what would fit instead.
pub fn check(bytes: u64, what: &str, largest: impl FnOnce(u64) -> String) -> Result<()> {
    match limit() {
        Some((limit, source)) if bytes > limit => Err(Error::TooLarge(format!(
            "{what} needs {}, more than the {} {source}: {}",
            show(bytes),
            show(limit),
            largest(limit)
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_powers_of_1024() {
        assert_eq!(parse("1000"), Ok(1000));
        assert_eq!(parse("512M"), Ok(512 << 20));
        assert_eq!(parse("24G"), Ok(24 << 30));
        assert_eq!(parse("1.5GB"), Ok(3 << 29));
        assert!(parse("lots").is_err());
        assert!(parse("12Q").is_err());
    }
}
