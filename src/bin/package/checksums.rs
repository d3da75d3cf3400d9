//! dist/SHA256SUMS: the SHA-256 of every shipped archive, in the format of GNU `sha256sum`
//! (`<64 hex digits><two spaces><path>`, paths relative to dist/ with forward slashes), so that
//! `cd dist && sha256sum -c SHA256SUMS` checks a download.
//!
//! Computed here (the `sha2` crate) rather than by calling `sha256sum`: the package command is
//! then the one step that makes a complete dist/, on any machine cargo runs on (coreutils'
//! sha256sum is not on Windows or macOS by that name), with no shell script to run after it.

use std::fmt::Write as _;
use std::path::Path;

use sha2::{Digest, Sha256};

/// Lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().fold(String::with_capacity(64), |mut hex, byte| {
        let _ = write!(hex, "{byte:02x}");
        hex
    })
}

/// Writes `dist`/SHA256SUMS for `files` (paths relative to `dist`, in that order).
pub fn write(dist: &Path, files: &[String]) -> Result<(), String> {
    let mut sums = String::new();
    for name in files {
        let path = dist.join(name);
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        sums.push_str(&format!("{}  {name}\n", sha256_hex(&bytes)));
    }
    let path = dist.join("SHA256SUMS");
    std::fs::write(&path, sums).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {} ({} files)", path.display(), files.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::sha256_hex;

    #[test]
    fn known_digests() {
        // FIPS 180-2, appendix B.1 ("abc") and the empty message.
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert_eq!(sha256_hex(b""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    }
}
