//! The fuzzer's mutation operators: each takes the bytes of an input and a
//! random stream and changes them in one way. A mutant is one to three
//! operators applied in turn to a seed, all drawn from the stream of its
//! index ([`voxpack::rng::FUZZ_STREAM`]), so the same seed gives the same
//! mutants on every machine.

use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::Rng;
use voxpack::limits;
use voxpack::rng::{FUZZ_STREAM, below, stream};

/// One way of changing an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// One to four single-bit flips.
    BitFlip,
    /// A run of 1..=16 bytes removed.
    DeleteBytes,
    /// One line removed.
    DeleteLine,
    /// A line, or a run of bytes, written twice.
    Duplicate,
    /// A number replaced by an extreme one (text), or 1, 2, 4 or 8 bytes
    /// overwritten by an extreme integer or float (binary files).
    Extreme,
    /// The keys of two `key = value` (or `key: value`) lines exchanged.
    SwapKeys,
    /// Two `[section]` headers exchanged, so their keys change sections.
    SwapSections,
    /// The input cut short.
    Truncate,
}

/// Every operator.
pub const OPS: [Op; 8] = [
    Op::BitFlip,
    Op::DeleteBytes,
    Op::DeleteLine,
    Op::Duplicate,
    Op::Extreme,
    Op::SwapKeys,
    Op::SwapSections,
    Op::Truncate,
];

/// What the stream draws from: every operator once and the extreme
/// numbers three times more, since a value past a limit is what reaches
/// furthest into a scene that still parses.
const DRAWN: [Op; 11] = [
    Op::BitFlip,
    Op::DeleteBytes,
    Op::DeleteLine,
    Op::Duplicate,
    Op::Extreme,
    Op::Extreme,
    Op::Extreme,
    Op::Extreme,
    Op::SwapKeys,
    Op::SwapSections,
    Op::Truncate,
];

/// The numbers a textual number is replaced by: the edges of the integer
/// types, the ends of f64, the values that are not numbers, a digit string
/// no integer type holds, and each hard limit of `src/limits.rs` and one
/// past it.
pub fn extremes() -> Vec<String> {
    let mut v: Vec<String> = [
        "0",
        "-1",
        "-0",
        "2147483647",
        "2147483648",
        "4294967295",
        "4294967296",
        "9223372036854775807",
        "9223372036854775808",
        "18446744073709551615",
        "18446744073709551616",
        "1e308",
        "-1e308",
        "1e-308",
        "nan",
        "inf",
        "-inf",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for limit in [
        limits::MAX_PARTICLE_EXTENT as u64,
        limits::MAX_BOX_SIDE as u64,
        limits::MAX_PARTICLES,
        limits::MAX_CLASSES as u64,
    ] {
        v.push(limit.to_string());
        v.push((limit + 1).to_string());
    }
    v.push(format!("{:e}", limits::MAX_CHECKPOINT_SECONDS));
    v.push("9".repeat(400));
    v.push(format!("1{}", "0".repeat(40)));
    v
}

/// Little-endian values a binary field is overwritten with.
fn binary_extremes() -> Vec<Vec<u8>> {
    vec![
        0u32.to_le_bytes().to_vec(),
        u32::MAX.to_le_bytes().to_vec(),
        (1u32 << 31).to_le_bytes().to_vec(),
        u16::MAX.to_le_bytes().to_vec(),
        u64::MAX.to_le_bytes().to_vec(),
        (1u64 << 63).to_le_bytes().to_vec(),
        f32::NAN.to_le_bytes().to_vec(),
        f32::INFINITY.to_le_bytes().to_vec(),
        f32::MAX.to_le_bytes().to_vec(),
        (-f32::MAX).to_le_bytes().to_vec(),
        f64::NAN.to_le_bytes().to_vec(),
        f64::MAX.to_le_bytes().to_vec(),
        vec![0xFF],
        vec![0x80],
    ]
}

/// A mutant: its bytes and the operators that made it.
#[derive(Clone, Debug)]
pub struct Mutant {
    pub bytes: Vec<u8>,
    pub ops: Vec<Op>,
}

/// Mutant `index` of `input` under fuzz seed `seed`; `binary` lets the
/// extreme-number operator overwrite raw fields.
pub fn mutant(seed: u64, index: u64, input: &[u8], binary: bool) -> Mutant {
    let mut rng = stream(seed, FUZZ_STREAM, index);
    mutate(&mut rng, input, binary)
}

/// One to three operators (half the mutants get one) applied to `input`,
/// drawn from `DRAWN`.
pub fn mutate(rng: &mut Xoshiro256PlusPlus, input: &[u8], binary: bool) -> Mutant {
    let n = match below(rng, 10) {
        0..=4 => 1,
        5..=7 => 2,
        _ => 3,
    };
    let mut bytes = input.to_vec();
    let mut ops = Vec::new();
    for _ in 0..n {
        let op = DRAWN[below(rng, DRAWN.len() as u64) as usize];
        apply(op, rng, &mut bytes, binary);
        ops.push(op);
    }
    Mutant { bytes, ops }
}

/// A uniform index in `0..n`, 0 for an empty range.
fn pick(rng: &mut impl Rng, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        below(rng, n as u64) as usize
    }
}

/// Applies `op` to `b`; an operator that finds nothing to act on (no line,
/// no number, one section) falls back to a simpler one, so every mutant
/// differs from its seed in some way.
pub fn apply(op: Op, rng: &mut impl Rng, b: &mut Vec<u8>, binary: bool) {
    match op {
        Op::BitFlip => {
            for _ in 0..1 + pick(rng, 4) {
                if !b.is_empty() {
                    let i = pick(rng, b.len());
                    b[i] ^= 1 << pick(rng, 8);
                }
            }
        }
        Op::DeleteBytes => {
            let at = pick(rng, b.len());
            let len = (1 + pick(rng, 16)).min(b.len() - at);
            b.drain(at..at + len);
        }
        Op::DeleteLine => {
            let lines = line_spans(b);
            let (s, e) = lines[pick(rng, lines.len())];
            b.drain(s..e);
        }
        Op::Duplicate => {
            if below(rng, 2) == 0 {
                let lines = line_spans(b);
                let (s, e) = lines[pick(rng, lines.len())];
                let copy = b[s..e].to_vec();
                let at = lines[pick(rng, lines.len())].0;
                b.splice(at..at, copy);
            } else {
                let at = pick(rng, b.len());
                let len = (1 + pick(rng, 32)).min(b.len() - at);
                let copy = b[at..at + len].to_vec();
                b.splice(at..at, copy);
            }
        }
        Op::Extreme => {
            let numbers = number_spans(b);
            if numbers.is_empty() || (binary && below(rng, 2) == 0) {
                let all = binary_extremes();
                let v = &all[pick(rng, all.len())];
                if b.len() >= v.len() {
                    let at = pick(rng, b.len() - v.len() + 1);
                    b[at..at + v.len()].copy_from_slice(v);
                }
            } else {
                let (s, e) = numbers[pick(rng, numbers.len())];
                let all = extremes();
                let v = all[pick(rng, all.len())].clone().into_bytes();
                b.splice(s..e, v);
            }
        }
        Op::SwapKeys => swap_two(key_spans(b), Op::DeleteLine, rng, b, binary),
        Op::SwapSections => swap_two(header_spans(b), Op::SwapKeys, rng, b, binary),
        Op::Truncate => {
            let len = pick(rng, b.len());
            b.truncate(len);
        }
    }
}

/// Exchanges two of `spans` in `b`, or applies `fallback` when there are
/// fewer than two.
fn swap_two(
    spans: Vec<(usize, usize)>,
    fallback: Op,
    rng: &mut impl Rng,
    b: &mut Vec<u8>,
    binary: bool,
) {
    if spans.len() < 2 {
        return apply(fallback, rng, b, binary);
    }
    let (i, j) = two(rng, spans.len());
    swap_spans(b, spans[i], spans[j]);
}

/// Two different indices below `n` (n ≥ 2), the lower first.
fn two(rng: &mut impl Rng, n: usize) -> (usize, usize) {
    let i = pick(rng, n);
    let j = (i + 1 + pick(rng, n - 1)) % n;
    (i.min(j), i.max(j))
}

/// Exchanges the non-overlapping spans `a` (first) and `c` of `b`.
fn swap_spans(b: &mut Vec<u8>, a: (usize, usize), c: (usize, usize)) {
    let mut out = b[..a.0].to_vec();
    out.extend_from_slice(&b[c.0..c.1]);
    out.extend_from_slice(&b[a.1..c.0]);
    out.extend_from_slice(&b[a.0..a.1]);
    out.extend_from_slice(&b[c.1..]);
    *b = out;
}

/// Byte spans of the lines of `b`, each with its newline; one empty span
/// for empty input.
pub fn line_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            spans.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() || spans.is_empty() {
        spans.push((start, b.len()));
    }
    spans
}

/// Spans of the numbers in `b`: a digit run with an optional sign, a
/// fraction and an exponent, not part of a word (so `x1` is left alone).
pub fn number_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() && (i == 0 || !word(b[i - 1])) {
            let mut s = i;
            if s > 0 && (b[s - 1] == b'-' || b[s - 1] == b'+') {
                s -= 1;
            }
            let mut e = i;
            while e < b.len() && (b[e].is_ascii_digit() || b[e] == b'.') {
                e += 1;
            }
            if e + 1 < b.len() && (b[e] == b'e' || b[e] == b'E') {
                let mut k = e + 1;
                if b[k] == b'-' || b[k] == b'+' {
                    k += 1;
                }
                if k < b.len() && b[k].is_ascii_digit() {
                    e = k;
                    while e < b.len() && b[e].is_ascii_digit() {
                        e += 1;
                    }
                }
            }
            spans.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    spans
}

/// Spans of the keys of `key = value` and `key: value` lines (the key,
/// without its indentation or the space before the separator).
pub fn key_spans(b: &[u8]) -> Vec<(usize, usize)> {
    line_spans(b)
        .into_iter()
        .filter_map(|(s, e)| {
            let line = &b[s..e];
            let sep = line.iter().position(|&c| c == b'=' || c == b':')?;
            let k0 = line.iter().position(|c| !c.is_ascii_whitespace())?;
            let k1 = line[..sep].iter().rposition(|c| !c.is_ascii_whitespace())? + 1;
            (k0 < k1 && line[k0] != b'#' && line[k0] != b'[').then_some((s + k0, s + k1))
        })
        .collect()
}

/// Spans of the `[section]` and `[[array]]` header lines (without the
/// newline).
pub fn header_spans(b: &[u8]) -> Vec<(usize, usize)> {
    line_spans(b)
        .into_iter()
        .filter(|&(s, e)| b[s..e].starts_with(b"["))
        .map(|(s, e)| (s, if b[e - 1] == b'\n' { e - 1 } else { e }))
        .collect()
}
