//! The Earth side of the clock: RFC 3339 UTC times, leap seconds and Julian
//! dates, up to Mars24's ΔtJ2000 (days of Terrestrial Time since J2000).
//!
//! UTC instants are POSIX seconds (`unix_s`): seconds since 1970-01-01T00:00Z
//! counting every day as 86,400 s, as Mars24's step A-2 does with Java's
//! `currentTimeMillis`.
//!
//! TT − UTC (Mars24 step A-4): from 1972 on, TAI − UTC from the IERS leap
//! second table plus 32.184 s (63.184 s at Pathfinder's landing, 64.184 s in
//! the worked example of 2000, 69.184 s since 2017 — the constant recent
//! Mars24 versions use); before 1972 the page's polynomial
//! 64.184 + 59 T − 51.2 T² − 67.1 T³ − 16.4 T⁴ s, T in Julian centuries since
//! J2000. A future leap second, if one is ever announced, is not in the table.

/// Julian date of the Unix epoch, 1970-01-01T00:00:00 UT.
pub const JD_UNIX_EPOCH: f64 = 2_440_587.5;
/// Julian date of the J2000 epoch, 2000-01-01T12:00:00 TT.
pub const JD_J2000: f64 = 2_451_545.0;
/// Seconds in an Earth day.
pub const DAY_S: f64 = 86_400.0;
/// TT − TAI, seconds.
const TT_MINUS_TAI_S: f64 = 32.184;

/// TAI − UTC from the first instant of each listed UTC day (IERS Bulletin C).
const LEAP_SECONDS: [(i64, f64); 28] = [
    (days_from_civil(1972, 1, 1) * 86_400, 10.0),
    (days_from_civil(1972, 7, 1) * 86_400, 11.0),
    (days_from_civil(1973, 1, 1) * 86_400, 12.0),
    (days_from_civil(1974, 1, 1) * 86_400, 13.0),
    (days_from_civil(1975, 1, 1) * 86_400, 14.0),
    (days_from_civil(1976, 1, 1) * 86_400, 15.0),
    (days_from_civil(1977, 1, 1) * 86_400, 16.0),
    (days_from_civil(1978, 1, 1) * 86_400, 17.0),
    (days_from_civil(1979, 1, 1) * 86_400, 18.0),
    (days_from_civil(1980, 1, 1) * 86_400, 19.0),
    (days_from_civil(1981, 7, 1) * 86_400, 20.0),
    (days_from_civil(1982, 7, 1) * 86_400, 21.0),
    (days_from_civil(1983, 7, 1) * 86_400, 22.0),
    (days_from_civil(1985, 7, 1) * 86_400, 23.0),
    (days_from_civil(1988, 1, 1) * 86_400, 24.0),
    (days_from_civil(1990, 1, 1) * 86_400, 25.0),
    (days_from_civil(1991, 1, 1) * 86_400, 26.0),
    (days_from_civil(1992, 7, 1) * 86_400, 27.0),
    (days_from_civil(1993, 7, 1) * 86_400, 28.0),
    (days_from_civil(1994, 7, 1) * 86_400, 29.0),
    (days_from_civil(1996, 1, 1) * 86_400, 30.0),
    (days_from_civil(1997, 7, 1) * 86_400, 31.0),
    (days_from_civil(1999, 1, 1) * 86_400, 32.0),
    (days_from_civil(2006, 1, 1) * 86_400, 33.0),
    (days_from_civil(2009, 1, 1) * 86_400, 34.0),
    (days_from_civil(2012, 7, 1) * 86_400, 35.0),
    (days_from_civil(2015, 7, 1) * 86_400, 36.0),
    (days_from_civil(2017, 1, 1) * 86_400, 37.0),
];

/// Days from 1970-01-01 to a proleptic Gregorian date (H. Hinnant's algorithm).
pub const fn days_from_civil(year: i64, month: i64, day: i64) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let year_of_era = y - era * 400;
    let month_from_march = (month + 9) % 12;
    let day_of_year = (153 * month_from_march + 2) / 5 + day - 1;
    let day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    era * 146_097 + day_of_era - 719_468
}

/// Parses an RFC 3339 date-time (`1997-07-04T16:56:55Z`, optional fraction,
/// `Z` or a `±hh:mm` offset) into POSIX seconds. A leap second `:60` counts as
/// the first instant of the next minute. The error is the reason.
pub fn parse_rfc3339(text: &str) -> Result<f64, &'static str> {
    const SHAPE: &str = "not of the form YYYY-MM-DDTHH:MM:SS[.fff](Z|±hh:mm)";
    let b = text.as_bytes();
    if b.len() < 20 || b[4] != b'-' || b[7] != b'-' || b[13] != b':' || b[16] != b':' {
        return Err(SHAPE);
    }
    if !matches!(b[10], b'T' | b't' | b' ') {
        return Err(SHAPE);
    }
    let year = digits(&b[0..4]).ok_or(SHAPE)?;
    let month = digits(&b[5..7]).ok_or(SHAPE)?;
    let day = digits(&b[8..10]).ok_or(SHAPE)?;
    let hour = digits(&b[11..13]).ok_or(SHAPE)?;
    let minute = digits(&b[14..16]).ok_or(SHAPE)?;
    let second = digits(&b[17..19]).ok_or(SHAPE)?;
    let mut rest = &b[19..];
    let mut fraction = 0.0;
    if rest.first() == Some(&b'.') {
        let n = rest[1..].iter().take_while(|c| c.is_ascii_digit()).count();
        if n == 0 {
            return Err(SHAPE);
        }
        let mut scale = 0.1;
        for &c in &rest[1..=n] {
            fraction += f64::from(c - b'0') * scale;
            scale *= 0.1;
        }
        rest = &rest[1 + n..];
    }
    let offset_s = match rest {
        [b'Z' | b'z'] => 0,
        [sign @ (b'+' | b'-'), h1, h2, b':', m1, m2] => {
            let hours = digits(&[*h1, *h2]).ok_or(SHAPE)?;
            let minutes = digits(&[*m1, *m2]).ok_or(SHAPE)?;
            if hours > 23 || minutes > 59 {
                return Err("time offset out of range");
            }
            let s = hours * 3600 + minutes * 60;
            if *sign == b'-' {
                -s
            } else {
                s
            }
        }
        _ => return Err(SHAPE),
    };
    if !(1..=12).contains(&month) {
        return Err("month out of range");
    }
    if day < 1 || day > days_in_month(year, month) {
        return Err("day out of range for the month");
    }
    if hour > 23 || minute > 59 || second > 60 {
        return Err("time of day out of range");
    }
    let whole = days_from_civil(year, month, day) * 86_400 + hour * 3600 + minute * 60 + second - offset_s;
    Ok(whole as f64 + fraction)
}

fn digits(bytes: &[u8]) -> Option<i64> {
    bytes.iter().try_fold(0_i64, |acc, &c| c.is_ascii_digit().then(|| acc * 10 + i64::from(c - b'0')))
}

fn days_in_month(year: i64, month: i64) -> i64 {
    match month {
        2 if (year % 4 == 0 && year % 100 != 0) || year % 400 == 0 => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// Julian date (UT) of a POSIX instant (Mars24 A-2).
pub fn julian_date_utc(unix_s: f64) -> f64 {
    JD_UNIX_EPOCH + unix_s / DAY_S
}

/// TT − UTC at a UTC instant, seconds (Mars24 A-4; see the module notes).
pub fn tt_minus_utc_s(unix_s: f64) -> f64 {
    let first = LEAP_SECONDS[0].0 as f64;
    if unix_s < first {
        let t = (julian_date_utc(unix_s) - JD_J2000) / 36_525.0;
        return 64.184 + t * (59.0 + t * (-51.2 + t * (-67.1 - 16.4 * t)));
    }
    let tai_minus_utc =
        LEAP_SECONDS.iter().take_while(|&&(start, _)| start as f64 <= unix_s).last().map_or(10.0, |e| e.1);
    tai_minus_utc + TT_MINUS_TAI_S
}

/// Mars24's ΔtJ2000: days of Terrestrial Time since J2000 at a UTC instant.
pub fn j2000_tt_days(unix_s: f64) -> f64 {
    julian_date_utc(unix_s) - JD_J2000 + tt_minus_utc_s(unix_s) / DAY_S
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sol_utc_parses_rfc3339() {
        assert_eq!(parse_rfc3339("1970-01-01T00:00:00Z"), Ok(0.0));
        assert_eq!(parse_rfc3339("2000-01-06T00:00:00Z"), Ok(947_116_800.0));
        assert_eq!(parse_rfc3339("1997-07-04T16:56:55Z"), Ok(868_035_415.0));
        assert_eq!(parse_rfc3339("1997-07-04T18:56:55+02:00"), Ok(868_035_415.0));
        assert_eq!(parse_rfc3339("2000-02-29t00:00:00.25z"), Ok(951_782_400.25));
        assert_eq!(parse_rfc3339("1969-12-31T23:59:59Z"), Ok(-1.0));
    }

    #[test]
    fn sol_utc_rejects_malformed_times() {
        for bad in ["", "1997-07-04", "1997-07-04T16:56:55", "1997-13-04T16:56:55Z", "1999-02-29T00:00:00Z"] {
            assert!(parse_rfc3339(bad).is_err(), "{bad}");
        }
        for bad in ["1997-07-04T24:00:00Z", "1997-07-04T16:56:55.Z", "1997-07-04T16:56:55+2:00", "x997-07-04T16:56:55Z"]
        {
            assert!(parse_rfc3339(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn sol_utc_tt_offsets_follow_the_leap_seconds() {
        assert_eq!(tt_minus_utc_s(947_116_800.0), 64.184); // the worked example, 2000
        assert_eq!(tt_minus_utc_s(868_035_415.0), 63.184); // Pathfinder's landing
        assert_eq!(tt_minus_utc_s(days_from_civil(1997, 7, 1) as f64 * DAY_S - 1.0), 62.184);
        assert_eq!(tt_minus_utc_s(days_from_civil(2024, 1, 1) as f64 * DAY_S), 69.184);
        let before_1972 = tt_minus_utc_s(days_from_civil(1965, 1, 1) as f64 * DAY_S);
        assert!((30.0..45.0).contains(&before_1972), "{before_1972}");
    }
}
