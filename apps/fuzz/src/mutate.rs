//! The mutator: from valid seed inputs to near-valid and arbitrary ones, deterministically
//! from a seeded ChaCha RNG.
//!
//! One input is either fully random bytes (1 in 16) or a seed put through one to eight
//! stacked mutations, each picked at random: flip a bit, overwrite a byte with a random or
//! boundary value, insert random bytes, delete a range, truncate, duplicate a chunk in
//! place (up to 64 copies, for inputs that grow), splice in a chunk of another seed, replace
//! a decimal number by an extreme one (`1e308`, `NaN`, `inf`, `-1`, `18446744073709551615`,
//! …), overwrite 1, 2, 4 or 8 bytes with a little-endian boundary integer or float bits,
//! overwrite what looks like a binary float field (or a small count) with an extreme one,
//! insert a token of the target's dictionary, and duplicate, delete or swap whole lines.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Decimal replacements for a number found in the input.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "-2",
    "0.5",
    "1e308",
    "-1e308",
    "1e309",
    "1e-320",
    "5e-324",
    "1e999999",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "infinity",
    "+inf",
    "127",
    "128",
    "255",
    "256",
    "-129",
    "32767",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "-2147483648",
    "-2147483649",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "1.7976931348623157e308",
    "0x10",
    "1_000",
    "",
];

/// Little-endian boundary values for binary formats.
const BINARY: &[u64] = &[
    0,
    1,
    2,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0x8000,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x1_0000_0000,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
    0x7ff8_0000_0000_0000, // NaN
    0x7ff0_0000_0000_0000, // +inf
    0xfff0_0000_0000_0000, // -inf
    0xbff0_0000_0000_0000, // -1.0
    0x0000_0000_0000_0001, // smallest subnormal
    0x7fef_ffff_ffff_ffff, // f64::MAX
];

/// Inputs at most this long: longer results are truncated.
pub const MAX_INPUT: usize = 1 << 20;

/// Makes inputs for one target from its seeds and dictionary.
pub struct Mutator<'a> {
    /// Valid inputs to start from (at least one).
    pub seeds: &'a [Vec<u8>],
    /// Tokens worth inserting (keys, column names, delimiters).
    pub dictionary: &'a [&'a [u8]],
}

impl Mutator<'_> {
    /// The next input.
    pub fn input(&self, rng: &mut ChaCha8Rng) -> Vec<u8> {
        if self.seeds.is_empty() || rng.gen_ratio(1, 16) {
            return random_bytes(rng);
        }
        let mut data = self.seeds.choose(rng).cloned().unwrap_or_default();
        let rounds = 1 + (rng.gen::<u32>() % 8).min(rng.gen::<u32>() % 8);
        for _ in 0..rounds {
            self.mutate(&mut data, rng);
        }
        data.truncate(MAX_INPUT);
        data
    }

    fn mutate(&self, d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
        match rng.gen_range(0..16) {
            14 => float_field(d, rng),
            15 => int_field(d, rng),
            0 => flip_bit(d, rng),
            1 => set_byte(d, rng),
            2 => insert_random(d, rng),
            3 => delete_range(d, rng),
            4 => truncate(d, rng),
            5 => duplicate_chunk(d, rng),
            6 => self.splice(d, rng),
            7 | 8 => replace_number(d, rng),
            9 => overwrite_binary(d, rng),
            10 => self.insert_token(d, rng),
            11 => duplicate_line(d, rng),
            12 => delete_line(d, rng),
            _ => swap_lines(d, rng),
        }
    }

    fn splice(&self, d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
        let Some(other) = self.seeds.choose(rng) else {
            return;
        };
        if other.is_empty() {
            return;
        }
        let (a, b) = range(other.len(), rng);
        let at = rng.gen_range(0..=d.len());
        if rng.gen_bool(0.5) {
            d.splice(at..at, other[a..b].iter().copied());
        } else {
            let end = (at + (b - a)).min(d.len());
            d.splice(at..end, other[a..b].iter().copied());
        }
    }

    fn insert_token(&self, d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
        let token: &[u8] = match self.dictionary.choose(rng) {
            Some(t) if rng.gen_bool(0.8) => t,
            _ => NUMBERS.choose(rng).map_or(&b""[..], |s| s.as_bytes()),
        };
        let at = rng.gen_range(0..=d.len());
        d.splice(at..at, token.iter().copied());
    }
}

/// Fully random input: short, either any bytes or printable ASCII with newlines.
fn random_bytes(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let len = rng.gen_range(0..=512);
    if rng.gen_bool(0.5) {
        (0..len).map(|_| rng.gen()).collect()
    } else {
        const ALPHABET: &[u8] = b"0123456789.,-+e:# \n\"[]{}=abcxyz";
        (0..len)
            .map(|_| ALPHABET[rng.gen_range(0..ALPHABET.len())])
            .collect()
    }
}

/// A random non-empty range `a..b` of `0..len` (`len > 0`), usually short.
fn range(len: usize, rng: &mut ChaCha8Rng) -> (usize, usize) {
    let a = rng.gen_range(0..len);
    let max = (len - a).min(if rng.gen_bool(0.8) { 16 } else { len });
    let b = a + rng.gen_range(1..=max.max(1));
    (a, b.min(len))
}

fn flip_bit(d: &mut [u8], rng: &mut ChaCha8Rng) {
    if !d.is_empty() {
        let i = rng.gen_range(0..d.len());
        d[i] ^= 1 << rng.gen_range(0..8);
    }
}

fn set_byte(d: &mut [u8], rng: &mut ChaCha8Rng) {
    const SPECIAL: &[u8] = &[
        0, 0xff, 0x7f, 0x80, b'\n', b'\r', b',', b'"', b'#', b'-', b'.',
    ];
    if !d.is_empty() {
        let i = rng.gen_range(0..d.len());
        d[i] = if rng.gen_bool(0.5) {
            SPECIAL[rng.gen_range(0..SPECIAL.len())]
        } else {
            rng.gen()
        };
    }
}

fn insert_random(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let at = rng.gen_range(0..=d.len());
    let n = rng.gen_range(1..=8);
    let bytes: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
    d.splice(at..at, bytes);
}

fn delete_range(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    if !d.is_empty() {
        let (a, b) = range(d.len(), rng);
        d.drain(a..b);
    }
}

fn truncate(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let at = rng.gen_range(0..=d.len());
    d.truncate(at);
}

fn duplicate_chunk(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    if d.is_empty() {
        return;
    }
    let (a, b) = range(d.len(), rng);
    let chunk = d[a..b].to_vec();
    let copies = if rng.gen_bool(0.8) {
        1
    } else {
        rng.gen_range(2..=64)
    };
    let at = if rng.gen_bool(0.5) {
        b
    } else {
        rng.gen_range(0..=d.len())
    };
    let repeated: Vec<u8> = chunk
        .iter()
        .copied()
        .cycle()
        .take(chunk.len() * copies)
        .collect();
    d.splice(at..at, repeated);
}

/// Byte ranges of the decimal numbers in `d` (digits with an optional sign, point and
/// exponent).
fn numbers(d: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < d.len() {
        if d[i].is_ascii_digit() {
            let mut a = i;
            if a > 0 && (d[a - 1] == b'-' || d[a - 1] == b'+') {
                a -= 1;
            }
            let mut b = i;
            while b < d.len()
                && (d[b].is_ascii_digit()
                    || d[b] == b'.'
                    || ((d[b] == b'e' || d[b] == b'E') && b + 1 < d.len())
                    || ((d[b] == b'-' || d[b] == b'+') && matches!(d[b - 1], b'e' | b'E')))
            {
                b += 1;
            }
            out.push((a, b));
            i = b;
        } else {
            i += 1;
        }
    }
    out
}

fn replace_number(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let found = numbers(d);
    let Some(&(a, b)) = found.choose(rng) else {
        return insert_random(d, rng);
    };
    let new: Vec<u8> = if rng.gen_ratio(1, 4) {
        // A random integer of random width and sign.
        let x: i64 = rng.gen::<i64>() >> rng.gen_range(0..63);
        x.to_string().into_bytes()
    } else {
        NUMBERS
            .choose(rng)
            .copied()
            .unwrap_or("0")
            .as_bytes()
            .to_vec()
    };
    d.splice(a..b, new);
}

fn overwrite_binary(d: &mut [u8], rng: &mut ChaCha8Rng) {
    let width = *[1usize, 2, 4, 8].choose(rng).unwrap_or(&8);
    if d.len() < width {
        return;
    }
    let v = if rng.gen_ratio(1, 4) {
        rng.gen::<u64>()
    } else {
        *BINARY.choose(rng).unwrap_or(&0)
    };
    let at = rng.gen_range(0..=d.len() - width);
    // Aligned half the time: binary formats put their fields at multiples of 4 or 8.
    let at = if rng.gen_bool(0.5) {
        at - at % width
    } else {
        at
    };
    d[at..at + width].copy_from_slice(&v.to_le_bytes()[..width]);
}

/// Extreme floats for [`float_field`].
const FLOATS: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    1e300,
    -1e300,
    5e-324,
    f64::MAX,
];

/// Overwrites a little-endian `f64` field of a binary format with an extreme value: the field
/// is found as 8 bytes, at any offset, that read as a float of everyday magnitude (or zero).
fn float_field(d: &mut [u8], rng: &mut ChaCha8Rng) {
    let found: Vec<usize> = (0..d.len().saturating_sub(7))
        .filter(|&i| {
            let x = f64::from_le_bytes(d[i..i + 8].try_into().expect("8 bytes")).abs();
            x == 0.0 || (1e-9..1e9).contains(&x)
        })
        .collect();
    if let Some(&i) = found.choose(rng) {
        let v = FLOATS[rng.gen_range(0..FLOATS.len())];
        d[i..i + 8].copy_from_slice(&v.to_le_bytes());
    }
}

/// Overwrites a little-endian count (a `u32` or `u64` holding a small number, at any offset)
/// with a boundary value.
fn int_field(d: &mut [u8], rng: &mut ChaCha8Rng) {
    let wide = rng.gen_bool(0.5);
    let width = if wide { 8 } else { 4 };
    let found: Vec<usize> = (0..d.len().saturating_sub(width - 1))
        .filter(|&i| {
            let mut b = [0u8; 8];
            b[..width].copy_from_slice(&d[i..i + width]);
            (1..1 << 20).contains(&u64::from_le_bytes(b))
        })
        .collect();
    if let Some(&i) = found.choose(rng) {
        let v = *BINARY.choose(rng).unwrap_or(&0);
        d[i..i + width].copy_from_slice(&v.to_le_bytes()[..width]);
    }
}

/// Byte ranges of the lines of `d`, newlines included.
fn lines(d: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &b) in d.iter().enumerate() {
        if b == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < d.len() {
        out.push((start, d.len()));
    }
    out
}

fn duplicate_line(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let l = lines(d);
    if let Some(&(a, b)) = l.choose(rng) {
        let line = d[a..b].to_vec();
        let &(at, _) = l.choose(rng).unwrap_or(&(a, b));
        d.splice(at..at, line);
    }
}

fn delete_line(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    if let Some(&(a, b)) = lines(d).choose(rng) {
        d.drain(a..b);
    }
}

fn swap_lines(d: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let l = lines(d);
    if l.len() < 2 {
        return;
    }
    let i = rng.gen_range(0..l.len() - 1);
    let ((a, b), (c, e)) = (l[i], l[i + 1]);
    let mut swapped = d[c..e].to_vec();
    if !swapped.ends_with(b"\n") {
        swapped.push(b'\n');
    }
    let mut first = d[a..b].to_vec();
    if e == d.len() && !d.ends_with(b"\n") {
        first.pop();
    }
    swapped.extend(first);
    d.splice(a..e, swapped);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn numbers_are_found_with_sign_and_exponent() {
        let d = b"a,-1.5e-3,x7,+2";
        let found: Vec<&[u8]> = numbers(d).iter().map(|&(a, b)| &d[a..b]).collect();
        assert_eq!(found, [&b"-1.5e-3"[..], b"7", b"+2"]);
    }

    #[test]
    fn the_same_seed_gives_the_same_inputs() {
        let seeds = vec![b"source,target,weight\n0,1,2\n".to_vec()];
        let m = Mutator {
            seeds: &seeds,
            dictionary: &[b"shift_x"],
        };
        let run = |s| {
            let mut rng = ChaCha8Rng::seed_from_u64(s);
            (0..200).map(|_| m.input(&mut rng)).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }
}
