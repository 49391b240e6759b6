//! Writing results: time series as CSV, and files that appear whole or not at all.
//!
//! One file per concept: `csv_trace` (the CSV time series), `atomic_file` (a file that appears
//! whole or not at all, and the temporaries a signal handler removes) and `run_inputs` (the
//! files a run reads, which no output may overwrite).

mod atomic_file;
mod csv_trace;
mod run_inputs;

pub use atomic_file::{AtomicFile, MAX_FILE_NAME_BYTES, remove_pending_temporaries};
pub use csv_trace::CsvTrace;
pub use run_inputs::{RunInputs, refuse_overwriting_inputs, write_atomically};

#[cfg(test)]
mod tests {
    use super::atomic_file::temporary_name;
    use super::*;
    use std::io::Write;
    use std::path::{Path, PathBuf};

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ema-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_dropped_file_leaves_the_old_one_and_no_temporary() {
        let dir = scratch("drop");
        let path = dir.join("out.csv");
        std::fs::write(&path, "old").unwrap();
        let mut file = AtomicFile::create(&path).unwrap();
        file.write_all(b"half a file").unwrap();
        assert_eq!(leftovers(&dir).len(), 1);
        drop(file);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert!(leftovers(&dir).is_empty());
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unusable_destinations_are_refused_before_anything_is_written() {
        let dir = scratch("refuse");
        let err = AtomicFile::create(&dir).err().unwrap();
        assert!(err.to_string().contains("is a directory"), "{err}");
        let err = AtomicFile::create(&dir.join("missing/out.csv"))
            .err()
            .unwrap();
        assert!(err.to_string().contains("does not exist"), "{err}");
        let file = dir.join("plain");
        std::fs::write(&file, "x").unwrap();
        let err = AtomicFile::create(&file.join("out.csv")).err().unwrap();
        assert!(err.to_string().contains("is not a directory"), "{err}");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_stale_temporary_name_is_skipped() {
        let dir = scratch("stale");
        let path = dir.join("out.csv");
        let stale = dir.join(format!(".out.csv.{}.0.tmp", std::process::id()));
        std::fs::write(&stale, "stale").unwrap();
        write_atomically(&path, b"whole").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "whole");
        assert_eq!(std::fs::read_to_string(&stale).unwrap(), "stale");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_file_is_kept_and_a_dangling_one_refused() {
        let dir = scratch("dangling");
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink("target.csv", &link).unwrap();
        let err = write_atomically(&link, b"through the link").unwrap_err();
        assert!(err.to_string().contains("dangling link"), "{err}");
        assert!(std::fs::symlink_metadata(dir.join("target.csv")).is_err());
        std::fs::write(dir.join("target.csv"), "old").unwrap();
        write_atomically(&link, b"through the link").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("target.csv")).unwrap(),
            "through the link"
        );
        // A chain of links ends at the same file.
        let outer = dir.join("outer.csv");
        std::os::unix::fs::symlink("link.csv", &outer).unwrap();
        write_atomically(&outer, b"twice").unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("target.csv")).unwrap(),
            "twice"
        );
        // A loop is refused, not followed for ever.
        std::os::unix::fs::symlink("loop_b", dir.join("loop_a")).unwrap();
        std::os::unix::fs::symlink("loop_a", dir.join("loop_b")).unwrap();
        let err = AtomicFile::create(&dir.join("loop_a")).err().unwrap();
        assert!(err.to_string().contains("symbolic links"), "{err}");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_fifos_are_refused_and_the_temporary_is_unique() {
        let dir = scratch("special");
        let err = write_atomically(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let err = write_atomically(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        // A file of the name another writer would use for its temporary is left alone.
        let bystander = dir.join("ema.fmu.part");
        std::fs::write(&bystander, "unrelated").unwrap();
        write_atomically(&dir.join("ema.fmu"), b"archive").unwrap();
        assert_eq!(std::fs::read_to_string(&bystander).unwrap(), "unrelated");
        let file = AtomicFile::create(&dir.join("out.csv")).unwrap();
        assert_eq!(
            leftovers(&dir).len(),
            1,
            "the temporary is in the target's directory"
        );
        drop(file);
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_temporary_name_fits_whenever_the_destination_does() {
        for length in [1, 200, 240, 254, 255] {
            let name = "é".repeat(length / 2) + &"x".repeat(length % 2);
            assert_eq!(name.len(), length);
            let temporary = temporary_name(&name, u32::MAX, 100);
            assert!(temporary.len() <= MAX_FILE_NAME_BYTES, "{length}");
            assert!(temporary.starts_with('.') && temporary.ends_with(".tmp"));
        }
        let dir = scratch("long");
        let path = dir.join("y".repeat(254));
        write_atomically(&path, b"long name").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "long name");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused() {
        let dir = scratch("input");
        let input = dir.join("p.toml");
        std::fs::write(&input, "[prsm]\n").unwrap();
        let inputs = [("parameter file", input.as_path())];
        let err = refuse_overwriting_inputs(&input, &inputs).unwrap_err();
        assert!(err.to_string().contains("parameter file"), "{err}");
        // The same file by another spelling, a hard link and a symbolic link.
        let spelled = dir.join(".").join("p.toml");
        assert!(refuse_overwriting_inputs(&spelled, &inputs).is_err());
        std::fs::hard_link(&input, dir.join("hard.toml")).unwrap();
        assert!(refuse_overwriting_inputs(&dir.join("hard.toml"), &inputs).is_err());
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("p.toml", dir.join("soft.toml")).unwrap();
            assert!(refuse_overwriting_inputs(&dir.join("soft.toml"), &inputs).is_err());
        }
        // Another file, or one that does not exist yet, is fine.
        std::fs::write(dir.join("other.csv"), "x").unwrap();
        refuse_overwriting_inputs(&dir.join("other.csv"), &inputs).unwrap();
        refuse_overwriting_inputs(&dir.join("new.csv"), &inputs).unwrap();
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "[prsm]\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
