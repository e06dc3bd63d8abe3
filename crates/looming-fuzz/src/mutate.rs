//! Pseudo-random inputs for the stable replay (`tests/replay.rs`): a few
//! libFuzzer-style mutations of a corpus input, seeded, so a CI failure
//! reproduces from its seed. No coverage feedback (that is what the
//! cargo-fuzz runs are for): these add bounded variety around the
//! checked-in corpus on every CI run.
//!
//! Mutations: flip a bit, set a byte, insert or overwrite with a token
//! that matters to the readers (separators, signs, huge and odd numbers,
//! `nan`, TOML brackets, PNG and JPEG magic), delete, duplicate or truncate
//! a range, splice in part of another input.

use looming_core::rng::SplitMix64;

/// Tokens worth inserting into CSV, TOML and image bytes.
const TOKENS: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b"\"",
    b"-",
    b"0",
    b"1e308",
    b"-1e308",
    b"1e-320",
    b"nan",
    b"inf",
    b"-inf",
    b"4294967296",
    b"18446744073709551616",
    b"=",
    b"[",
    b"]",
    b"[[runs]]",
    b"{}",
    b"\xff",
    b"\x00",
    b"\x89PNG\r\n\x1a\n",
    b"\xff\xd8\xff",
    b"IHDR",
    b"\x7f\xff\xff\xff",
];

/// A mutation of `base`, with `other` for splices, at most `max_len`
/// bytes: 1 to 8 stacked random edits drawn from `rng`.
pub fn mutate(base: &[u8], other: &[u8], max_len: usize, rng: &mut SplitMix64) -> Vec<u8> {
    let mut data = base.to_vec();
    let edits = 1 + rng.next_below(8);
    for _ in 0..edits {
        edit(&mut data, other, rng);
    }
    data.truncate(max_len);
    data
}

/// A position in `0..=len` (or `0..len` with `inside`).
fn position(len: usize, inside: bool, rng: &mut SplitMix64) -> usize {
    let bound = if inside { len } else { len + 1 };
    let bound = u32::try_from(bound).unwrap_or(u32::MAX);
    rng.next_below(bound) as usize
}

/// One random edit of `data`.
fn edit(data: &mut Vec<u8>, other: &[u8], rng: &mut SplitMix64) {
    let len = data.len();
    match rng.next_below(8) {
        0 if len > 0 => {
            let at = position(len, true, rng);
            data[at] ^= 1 << rng.next_below(8);
        }
        1 if len > 0 => {
            let at = position(len, true, rng);
            data[at] = (rng.next_u64() & 0xff) as u8;
        }
        2 | 3 => {
            let token = TOKENS[rng.next_below(TOKENS.len() as u32) as usize];
            let at = position(len, false, rng);
            if rng.next_below(2) == 0 || at + token.len() > len {
                data.splice(at..at, token.iter().copied());
            } else {
                data[at..at + token.len()].copy_from_slice(token);
            }
        }
        4 if len > 0 => {
            let start = position(len, true, rng);
            let end = start + 1 + position(len - start - 1, false, rng).min(64);
            data.drain(start..end);
        }
        5 if len > 0 => {
            let start = position(len, true, rng);
            let end = start + 1 + position(len - start - 1, false, rng).min(256);
            let copy = data[start..end].to_vec();
            let at = position(len, false, rng);
            data.splice(at..at, copy);
        }
        6 if len > 0 => {
            let at = position(len, false, rng);
            data.truncate(at);
        }
        7 if !other.is_empty() => {
            let start = position(other.len(), true, rng);
            let end = start + 1 + position(other.len() - start - 1, false, rng);
            let at = position(len, false, rng);
            data.splice(at..at, other[start..end].iter().copied());
        }
        _ => data.push((rng.next_u64() & 0xff) as u8),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutations_are_bounded_reproducible_and_change_the_input() {
        let base = b"t,divergence,accel\n0,-0.3,0\n0.033,-0.3,0\n";
        let mut changed = 0;
        for seed in 0..500 {
            let a = mutate(base, b"other,bytes", 40, &mut SplitMix64::new(seed));
            let b = mutate(base, b"other,bytes", 40, &mut SplitMix64::new(seed));
            assert_eq!(a, b);
            assert!(a.len() <= 40);
            changed += usize::from(a != base[..40]);
        }
        assert!(
            changed > 450,
            "only {changed} of 500 mutations changed the input"
        );
    }

    #[test]
    fn an_empty_input_can_grow() {
        let grown = (0..100)
            .map(|seed| mutate(b"", b"", 100, &mut SplitMix64::new(seed)))
            .filter(|data| !data.is_empty())
            .count();
        assert!(grown > 50, "{grown} of 100");
    }
}
