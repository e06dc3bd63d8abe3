//! The IMU log reader (`--imu imu.csv`) on arbitrary bytes, then the frame
//! rotations it gives over its own span: an error or a value, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use looming::io::imu::ImuLog;

fuzz_target!(|data: &[u8]| {
    let Ok(dir) = tempfile::tempdir() else { return };
    let path = dir.path().join("imu.csv");
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let Ok(log) = ImuLog::read(&path) else { return };
    let (start_s, end_s) = log.span_s();
    let middle_s = start_s + (end_s - start_s) / 2.0;
    let _ = log.frame_rotation(None, start_s);
    let _ = log.frame_rotation(Some(start_s), middle_s);
    let _ = log.frame_rotation(Some(middle_s), end_s);
    let _ = log.frame_motion(start_s, end_s);
});
