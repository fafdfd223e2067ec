//! A deterministic mutation fuzzer that needs nothing but the stable
//! toolchain: it takes the seed corpus, applies random byte-level and
//! dictionary mutations (xorshift64*, fixed seed), and runs
//! [`Target::check`] on each input under `catch_unwind`, timing it.
//!
//! It is not coverage guided (libFuzzer is, see docs/fuzzing.md); as a cheap
//! stand-in, inputs that a reader accepts join the pool, so mutations reach
//! past the first error.

use std::panic::{self, AssertUnwindSafe};
use std::time::{Duration, Instant};

use crate::seeds;
use crate::Target;

/// Largest input the mutator makes [bytes].
pub const MAX_INPUT_BYTES: usize = 128 * 1024;

/// Accepted inputs kept in the pool, besides the seeds.
const MAX_POOL_GROWTH: usize = 256;

/// How long a run goes on.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Stop after this many inputs.
    pub iterations: Option<u64>,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// One input taking longer than this is a failure (a hang) [s].
    pub input_timeout: Duration,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Inputs tried, seeds included.
    pub inputs: u64,
    /// Seeds in the corpus.
    pub seeds: usize,
    /// Inputs added to the pool because they were accepted.
    pub pool_added: usize,
    /// The slowest input [s] and its length [bytes].
    pub slowest: Duration,
    pub slowest_len: usize,
    /// Wall time of the run [s].
    pub elapsed: Duration,
}

/// An input that broke the property: it panicked or took too long.
#[derive(Clone, Debug)]
pub struct Failure {
    pub target: Target,
    pub input: Vec<u8>,
    pub message: String,
}

/// xorshift64* (Vigna 2016): small, fast, and the same sequence everywhere.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Runs `target.check` on `input`, turning a panic or a timeout into a
/// [`Failure`]; returns the time taken. The check runs on its own thread, so
/// a true hang is reported after `timeout` (the stuck thread is abandoned;
/// callers stop at the first failure).
pub fn run_one(target: Target, input: &[u8], timeout: Duration) -> Result<Duration, Failure> {
    let failure = |message: String| Failure {
        target,
        input: input.to_vec(),
        message,
    };
    let (done, result) = std::sync::mpsc::channel();
    let owned = input.to_vec();
    let start = Instant::now();
    std::thread::Builder::new()
        .name(format!("fuzz-{}", target.name()))
        .spawn(move || {
            let outcome = panic::catch_unwind(AssertUnwindSafe(|| target.check(&owned)));
            let _ = done.send(outcome.map_err(|payload| {
                payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "non-string panic".into())
            }));
        })
        .map_err(|e| failure(format!("could not start a thread: {e}")))?;
    let outcome = result.recv_timeout(timeout);
    let took = start.elapsed();
    match outcome {
        Ok(Ok(())) => Ok(took),
        Ok(Err(message)) => Err(failure(format!("panicked: {message}"))),
        Err(_) => Err(failure(format!(
            "still running after {:.2} s (a hang)",
            timeout.as_secs_f64()
        ))),
    }
}

/// Fuzzes `target` from its seed corpus until the budget is spent or an
/// input fails. `seed` fixes the sequence of mutations.
pub fn run(target: Target, seed: u64, budget: Budget) -> Result<Stats, Box<Failure>> {
    let corpus: Vec<Vec<u8>> = seeds::corpus(target).into_iter().map(|(_, b)| b).collect();
    run_with_corpus(target, corpus, seed, budget)
}

/// As [`run`], from the given seeds.
pub fn run_with_corpus(
    target: Target,
    corpus: Vec<Vec<u8>>,
    seed: u64,
    budget: Budget,
) -> Result<Stats, Box<Failure>> {
    let start = Instant::now();
    let mut stats = Stats {
        seeds: corpus.len(),
        ..Stats::default()
    };
    let mut pool = corpus;
    if pool.is_empty() {
        pool.push(Vec::new());
    }
    let dictionary = seeds::dictionary(target);
    let mut rng = Rng::new(seed);
    let note = |took: Duration, len: usize, stats: &mut Stats| {
        stats.inputs += 1;
        if took > stats.slowest {
            stats.slowest = took;
            stats.slowest_len = len;
        }
    };
    // Every seed as it is first.
    for input in &pool {
        let took = run_one(target, input, budget.input_timeout)?;
        note(took, input.len(), &mut stats);
    }
    let done = |stats: &Stats| {
        budget.iterations.is_some_and(|n| stats.inputs >= n)
            || budget.duration.is_some_and(|d| start.elapsed() >= d)
    };
    while !done(&stats) {
        let base = &pool[rng.below(pool.len())];
        let mut input = base.clone();
        let other = &pool[rng.below(pool.len())];
        let rounds = 1 + rng.below(4);
        for _ in 0..rounds {
            mutate(&mut input, other, dictionary, &mut rng);
        }
        input.truncate(MAX_INPUT_BYTES);
        let took = run_one(target, &input, budget.input_timeout)?;
        note(took, input.len(), &mut stats);
        if stats.pool_added < MAX_POOL_GROWTH && accepted(target, &input) {
            pool.push(input);
            stats.pool_added += 1;
        }
    }
    stats.elapsed = start.elapsed();
    Ok(stats)
}

/// Whether the reader accepts `input` (for scenes: whether it is TOML).
fn accepted(target: Target, input: &[u8]) -> bool {
    use muslin_formats::{read_solid_bytes, ImportOptions, SolidFormat};
    let format = match target {
        Target::Obj => SolidFormat::Obj,
        Target::Stl => SolidFormat::Stl,
        Target::Ply => SolidFormat::Ply,
        Target::FaceList => SolidFormat::FaceList,
        Target::GarmentCode | Target::Svg | Target::Dxf => {
            let text = String::from_utf8_lossy(input);
            let name = std::path::Path::new(target.file_name());
            return match target {
                Target::GarmentCode => muslin_formats::parse_garmentcode(&text, name).is_ok(),
                Target::Svg => muslin_formats::parse_svg(&text, name).is_ok(),
                _ => muslin_formats::parse_dxf_aama(&text, name, None).is_ok(),
            };
        }
        Target::Scene | Target::SceneBuild => {
            // Valid TOML is worth mutating further even when the schema
            // rejects it.
            return std::str::from_utf8(input)
                .is_ok_and(|text| toml::from_str::<toml::Table>(text).is_ok());
        }
    };
    read_solid_bytes(
        std::path::Path::new(target.file_name()),
        input,
        format,
        &ImportOptions::default(),
    )
    .is_ok()
}

/// One random edit of `input`.
fn mutate(input: &mut Vec<u8>, other: &[u8], dictionary: &[&[u8]], rng: &mut Rng) {
    let len = input.len();
    let at = |rng: &mut Rng, n: usize| if n == 0 { 0 } else { rng.below(n + 1) };
    match rng.below(10) {
        // Flip a bit.
        0 if len > 0 => {
            let i = rng.below(len);
            input[i] ^= 1 << rng.below(8);
        }
        // Set a byte to a random or a boundary value.
        1 if len > 0 => {
            let i = rng.below(len);
            const EDGES: [u8; 8] = [0, 0x7f, 0x80, 0xff, b'\n', b' ', b'-', b'9'];
            input[i] = if rng.below(2) == 0 {
                rng.next_u64() as u8
            } else {
                EDGES[rng.below(EDGES.len())]
            };
        }
        // Delete a range.
        2 if len > 0 => {
            let i = rng.below(len);
            let n = 1 + rng.below((len - i).min(64));
            input.drain(i..i + n);
        }
        // Duplicate a range (repeated records, longer lists).
        3 if len > 0 => {
            let i = rng.below(len);
            let n = 1 + rng.below((len - i).min(256));
            let chunk = input[i..i + n].to_vec();
            let j = at(rng, input.len());
            input.splice(j..j, chunk);
        }
        // Truncate.
        4 if len > 0 => input.truncate(rng.below(len)),
        // Overwrite 4 bytes with a boundary integer (binary counts, indices).
        5 if len >= 4 => {
            const WORDS: [u32; 8] = [
                0,
                1,
                3,
                0x7fff_ffff,
                0x8000_0000,
                0xffff_ffff,
                0x7fc0_0000, // f32 NaN
                0x7f80_0000, // f32 infinity
            ];
            let i = rng.below(len - 3);
            let w = WORDS[rng.below(WORDS.len())];
            let bytes = if rng.below(2) == 0 {
                w.to_le_bytes()
            } else {
                w.to_be_bytes()
            };
            input[i..i + 4].copy_from_slice(&bytes);
        }
        // Splice in part of another input.
        6 if !other.is_empty() => {
            let i = rng.below(other.len());
            let n = 1 + rng.below((other.len() - i).min(512));
            let j = at(rng, len);
            input.splice(j..j, other[i..i + n].iter().copied());
        }
        // Replace a number-like run of text with a dictionary token.
        7 if len > 0 => {
            let i = rng.below(len);
            let end = input[i..]
                .iter()
                .position(|b| b.is_ascii_whitespace() || *b == b',' || *b == b']')
                .map_or(len, |k| i + k);
            let token = dictionary[rng.below(dictionary.len())];
            input.splice(i..end, token.iter().copied());
        }
        // Insert a dictionary token.
        _ => {
            let token = dictionary[rng.below(dictionary.len())];
            let j = at(rng, len);
            input.splice(j..j, token.iter().copied());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_deterministic() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn mutation_never_panics_on_small_inputs() {
        let mut rng = Rng::new(3);
        for start in [&b""[..], b"a", b"abcd", b"abcdefgh"] {
            for _ in 0..2000 {
                let mut input = start.to_vec();
                mutate(&mut input, b"xyz", &[b"tok"], &mut rng);
            }
        }
    }
}
