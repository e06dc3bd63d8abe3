//! The IMU log reader (`--imu imu.csv`) on the bytes, then the frame
//! rotations and the mean acceleration it gives over its own span (start,
//! middle, end) and just outside it.

use looming::io::imu::ImuLog;

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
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
    let _ = log.frame_rotation(Some(end_s), start_s);
    let _ = log.frame_motion(start_s, end_s);
    let _ = log.frame_motion(middle_s, middle_s);
    let _ = log.attitude_at(middle_s);
    let _ = log.attitude_at(end_s + 1.0);
    let _ = log.check_covers(start_s - 1.0);
}
