//! The wall clock as the logs stamp it: Unix time, read in one place. A clock set before 1970 reads
//! as 0 (the stamps are for people and for matching logs, never for control).

use std::time::{Duration, SystemTime, UNIX_EPOCH};

fn since_epoch() -> Duration {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or(Duration::ZERO)
}

/// Unix time now, s.
pub fn unix_s() -> f64 {
    since_epoch().as_secs_f64()
}

/// Unix time now, ms.
pub fn unix_ms() -> i64 {
    i64::try_from(since_epoch().as_millis()).unwrap_or(i64::MAX)
}

/// Unix time now, µs (MAVLink's `time_unix_usec`, the tlog's frame stamps).
pub fn unix_us() -> u64 {
    u64::try_from(since_epoch().as_micros()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_units_read_the_same_clock() {
        let (s, ms, us) = (unix_s(), unix_ms(), unix_us());
        // After 2020 and before 2100, and the three within a second of each other.
        assert!(s > 1.577e9 && s < 4.1e9, "{s}");
        assert!((ms as f64 / 1e3 - s).abs() < 1.0, "{ms} ms vs {s} s");
        assert!((us as f64 / 1e6 - s).abs() < 1.0, "{us} µs vs {s} s");
    }
}
