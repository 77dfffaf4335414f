//! Files only this OS user may read (`admin.key`, `sign-in.url`): secrets the server
//! hands to whoever runs it, and to no other user of the machine.

use std::io::Write;
use std::path::Path;

/// Writes `text` and a newline to `path`, readable and writable by this user only
/// (mode 0600 on Unix). Whatever was at `path` is removed first and the file is created
/// anew (`O_EXCL`), so neither an old file's wider mode nor a planted symlink survives.
pub fn write(path: &Path, text: &str) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(0o600);
    }
    let mut f = opts.open(path)?;
    f.write_all(text.as_bytes())?;
    f.write_all(b"\n")
}

#[cfg(all(test, unix))]
mod tests {
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn the_file_is_mode_0600_even_where_a_wider_one_was() {
        let dir = std::env::temp_dir().join(format!("mst-private-{}", crate::store::random_hex(6)));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("secret");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        super::write(&path, "new").unwrap();
        let meta = std::fs::metadata(&path).unwrap();
        assert_eq!(meta.permissions().mode() & 0o777, 0o600);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
        let _ = std::fs::remove_dir_all(dir);
    }
}
