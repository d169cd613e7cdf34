//! Render state files: an accumulation saved to disk, to resume a render
//! (`--checkpoint`, `--resume`) or to merge the parts of a render split over
//! many machines (`--state-out`, `caustica merge`).
//!
//! The file holds, after a magic line and a format version, the film size,
//! the display settings (so `merge` can write a PNG without the scene), the
//! fingerprint of the scene as loaded and of every option that changes the
//! image ([`crate::Renderer::fingerprint`]; not the seed or the sample range,
//! so parts with their own seeds merge), the sample ranges it holds (seed,
//! first, end), the counters, both half streams' mean and count per pixel,
//! and last a BLAKE3 hash of everything before it, so a truncated or damaged
//! file is refused rather than read as a wrong image. Little-endian
//! throughout.
//!
//! Merging is exact: each half stream's merged mean is the count-weighted
//! mean of the parts' (in f64), the counts add, and the even/odd split by
//! sample index carries over, so the merged estimate and its error estimate
//! are those of one render of all the parts' samples (to f32 rounding).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::film::{self, Accumulation};
use crate::gpu::GpuAccumRecord;

/// Bumped whenever the layout or the meaning of a field changes.
pub const FORMAT_VERSION: u32 = 1;
const MAGIC: &[u8; 16] = b"caustica state\n\0";
/// Bytes before the ranges: magic, version, width, height, exposure, gamma,
/// fingerprint, range count.
const HEAD: usize = 16 + 4 * 5 + 32 + 4;
const RANGE: usize = 12;
const COUNTERS: usize = 24;
const RECORD: usize = std::mem::size_of::<GpuAccumRecord>();
const CHECKSUM: usize = 32;
/// More ranges than this is not a state caustica wrote (a merge of this
/// many parts would be one per pixel row of a 64k-row image).
const MAX_RANGES: usize = 1 << 16;

/// Which samples an accumulation holds: indices `first..end` of the random
/// streams of `seed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleRange {
    pub seed: u32,
    pub first: u32,
    pub end: u32,
}

impl SampleRange {
    /// Samples per pixel in the range.
    pub fn len(&self) -> u32 {
        self.end - self.first
    }

    pub fn is_empty(&self) -> bool {
        self.end == self.first
    }

    /// Whether the two ranges share a sample (same seed, overlapping).
    pub fn overlaps(&self, o: &SampleRange) -> bool {
        self.seed == o.seed && self.first < o.end && o.first < self.end
    }
}

impl std::fmt::Display for SampleRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "samples {}..{} of seed {}", self.first, self.end, self.seed)
    }
}

/// An accumulation with what it takes to resume or merge it.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// The scene and image options it was rendered from
    /// ([`crate::Renderer::fingerprint`]).
    pub fingerprint: [u8; 32],
    /// The scene's display settings, for PNGs written from the state alone.
    pub exposure: f32,
    pub gamma: f32,
    pub acc: Accumulation,
}

/// A writer that hashes what passes through it.
struct Hashing<W: Write> {
    inner: W,
    hasher: blake3::Hasher,
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl State {
    /// Writes the state to `w` (streamed: no copy of the film in memory).
    pub fn write_to(&self, w: impl Write) -> std::io::Result<()> {
        let acc = &self.acc;
        let mut h = Hashing {
            inner: BufWriter::new(w),
            hasher: blake3::Hasher::new(),
        };
        h.write_all(MAGIC)?;
        for v in [FORMAT_VERSION, acc.width, acc.height] {
            h.write_all(&v.to_le_bytes())?;
        }
        h.write_all(&self.exposure.to_le_bytes())?;
        h.write_all(&self.gamma.to_le_bytes())?;
        h.write_all(&self.fingerprint)?;
        h.write_all(&(acc.ranges.len() as u32).to_le_bytes())?;
        for r in &acc.ranges {
            for v in [r.seed, r.first, r.end] {
                h.write_all(&v.to_le_bytes())?;
            }
        }
        for v in [acc.nonfinite, acc.truncated, acc.skipped] {
            h.write_all(&v.to_le_bytes())?;
        }
        for (e, o) in acc.even.iter().zip(&acc.odd) {
            h.write_all(bytemuck::bytes_of(e))?;
            h.write_all(bytemuck::bytes_of(o))?;
        }
        let sum = h.hasher.finalize();
        h.inner.write_all(sum.as_bytes())?;
        h.inner.flush()
    }

    /// Writes the state to `path` atomically (a temporary file renamed
    /// over it, after an fsync): a reader, or a render killed mid-write,
    /// sees the old state or the new one, never half of one.
    pub fn write(&self, path: &Path) -> Result<()> {
        film::write_atomically(path, |tmp| -> std::io::Result<()> {
            let file = std::fs::File::create(tmp)?;
            self.write_to(&file)?;
            file.sync_all()
        })
    }

    /// Reads a state written by [`State::write`]; every way a file can be
    /// wrong (another format, a version, truncated, damaged, inconsistent
    /// counts) is an [`Error::State`] naming the file.
    pub fn read(path: &Path) -> Result<State> {
        let bytes = std::fs::read(path).map_err(|source| Error::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes).map_err(|message| Error::State {
            path: path.to_owned(),
            message,
        })
    }

    /// Parses the bytes of a state file.
    pub fn from_bytes(bytes: &[u8]) -> std::result::Result<State, String> {
        if bytes.len() < 16 || &bytes[..16] != MAGIC {
            return Err("not a caustica state file".into());
        }
        let u32_at = |at: usize| -> std::result::Result<u32, String> {
            bytes
                .get(at..at + 4)
                .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
                .ok_or_else(|| "truncated (ends inside its header)".to_string())
        };
        let version = u32_at(16)?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "state format version {version}; this caustica reads version {FORMAT_VERSION} (resume or merge it with the caustica that wrote it)"
            ));
        }
        let (width, height) = (u32_at(20)?, u32_at(24)?);
        let exposure = f32::from_bits(u32_at(28)?);
        let gamma = f32::from_bits(u32_at(32)?);
        let nranges = u32_at(HEAD - 4)? as usize;
        if nranges > MAX_RANGES {
            return Err(format!("damaged: {nranges} sample ranges"));
        }
        let pixels = (width as usize)
            .checked_mul(height as usize)
            .ok_or("damaged: impossible film size")?;
        let expected = pixels
            .checked_mul(2 * RECORD)
            .and_then(|r| r.checked_add(HEAD + nranges * RANGE + COUNTERS + CHECKSUM))
            .ok_or("damaged: impossible film size")?;
        if bytes.len() != expected {
            return Err(format!(
                "{} bytes where a {width}x{height} state holds {expected}: truncated or damaged",
                bytes.len()
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - CHECKSUM);
        if blake3::hash(body).as_bytes() != sum {
            return Err("damaged: its checksum does not match its contents".into());
        }
        let fingerprint: [u8; 32] = bytes[36..68].try_into().unwrap();
        let mut at = HEAD;
        let mut ranges = Vec::with_capacity(nranges);
        for _ in 0..nranges {
            let r = SampleRange {
                seed: u32_at(at)?,
                first: u32_at(at + 4)?,
                end: u32_at(at + 8)?,
            };
            if r.end < r.first {
                return Err(format!("damaged: sample range {}..{}", r.first, r.end));
            }
            ranges.push(r);
            at += RANGE;
        }
        let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        let (nonfinite, truncated, skipped) = (u64_at(at), u64_at(at + 8), u64_at(at + 16));
        at += COUNTERS;
        // The file's bytes need not be aligned in memory: read each record.
        let records: Vec<GpuAccumRecord> = bytes[at..at + pixels * 2 * RECORD]
            .chunks_exact(RECORD)
            .map(bytemuck::pod_read_unaligned)
            .collect();
        let samples: u64 = ranges.iter().map(|r| u64::from(r.len())).sum();
        let samples = u32::try_from(samples).map_err(|_| "damaged: more than 2^32 samples per pixel".to_string())?;
        let (even, odd): (Vec<_>, Vec<_>) = records.chunks_exact(2).map(|r| (r[0], r[1])).unzip();
        if let Some(i) = (0..pixels).find(|&i| u64::from(even[i].count) + u64::from(odd[i].count) > u64::from(samples))
        {
            return Err(format!(
                "damaged: pixel {i} counts more samples than its ranges hold ({samples})"
            ));
        }
        Ok(State {
            fingerprint,
            exposure,
            gamma,
            acc: Accumulation {
                width,
                height,
                even,
                odd,
                samples,
                ranges,
                nonfinite,
                truncated,
                skipped,
            },
        })
    }
}

/// Merges the parts of one render (each a state with its file's path, for
/// messages): the same scene and options, no sample in two parts. The
/// merged state holds every part's ranges.
pub fn merge(parts: &[(PathBuf, State)]) -> Result<State> {
    let Some(((first_path, first), rest)) = parts.split_first() else {
        return Err(Error::invalid("command line", "merge", "no state files given"));
    };
    let refuse = |path: &Path, message: String| Error::State {
        path: path.to_owned(),
        message,
    };
    for (path, s) in rest {
        if (s.acc.width, s.acc.height) != (first.acc.width, first.acc.height) {
            return Err(refuse(
                path,
                format!(
                    "a {}x{} film; {} is {}x{}",
                    s.acc.width,
                    s.acc.height,
                    first_path.display(),
                    first.acc.width,
                    first.acc.height
                ),
            ));
        }
        if s.fingerprint != first.fingerprint {
            return Err(refuse(
                path,
                format!(
                    "rendered from another scene or with other image options than {}: its parts cannot be merged",
                    first_path.display()
                ),
            ));
        }
    }
    // No sample index of one seed in two parts (nor twice in one).
    let all: Vec<(&Path, SampleRange)> = parts
        .iter()
        .flat_map(|(p, s)| s.acc.ranges.iter().map(move |r| (p.as_path(), *r)))
        .collect();
    for (i, (pa, a)) in all.iter().enumerate() {
        for (pb, b) in &all[i + 1..] {
            if a.overlaps(b) {
                return Err(refuse(
                    pb,
                    format!(
                        "holds {b}, which overlaps {a} of {}: a sample would count twice",
                        pa.display()
                    ),
                ));
            }
        }
    }
    let pixels = first.acc.even.len();
    let merge_half = |pick: fn(&Accumulation) -> &Vec<GpuAccumRecord>| -> Vec<GpuAccumRecord> {
        (0..pixels)
            .map(|i| {
                let (mut sum, mut count) = ([0f64; 3], 0u64);
                for (_, s) in parts {
                    let r = pick(&s.acc)[i];
                    for (acc, m) in sum.iter_mut().zip(r.mean) {
                        *acc += f64::from(m) * f64::from(r.count);
                    }
                    count += u64::from(r.count);
                }
                let n = count.max(1) as f64;
                GpuAccumRecord {
                    mean: sum.map(|v| (v / n) as f32),
                    count: count.min(u64::from(u32::MAX)) as u32,
                }
            })
            .collect()
    };
    let mut ranges: Vec<SampleRange> = all.iter().map(|(_, r)| *r).filter(|r| !r.is_empty()).collect();
    ranges.sort_by_key(|r| (r.seed, r.first));
    // Adjacent ranges of one seed are one range.
    let mut joined: Vec<SampleRange> = Vec::new();
    for r in ranges {
        match joined.last_mut() {
            Some(l) if l.seed == r.seed && l.end == r.first => l.end = r.end,
            _ => joined.push(r),
        }
    }
    let samples: u64 = joined.iter().map(|r| u64::from(r.len())).sum();
    let samples = u32::try_from(samples).map_err(|_| {
        Error::invalid(
            "command line",
            "merge",
            "the parts hold more than 2^32 samples per pixel",
        )
    })?;
    let sum = |f: fn(&Accumulation) -> u64| parts.iter().map(|(_, s)| f(&s.acc)).sum();
    Ok(State {
        fingerprint: first.fingerprint,
        exposure: first.exposure,
        gamma: first.gamma,
        acc: Accumulation {
            width: first.acc.width,
            height: first.acc.height,
            even: merge_half(|a| &a.even),
            odd: merge_half(|a| &a.odd),
            samples,
            ranges: joined,
            nonfinite: sum(|a| a.nonfinite),
            truncated: sum(|a| a.truncated),
            skipped: sum(|a| a.skipped),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(seed: u32, first: u32, end: u32, value: f32) -> State {
        let n = end - first;
        let rec = |count| GpuAccumRecord {
            mean: [value, value * 2.0, 1.0],
            count,
        };
        State {
            fingerprint: [7; 32],
            exposure: 1.0,
            gamma: 2.2,
            acc: Accumulation {
                width: 2,
                height: 1,
                even: vec![rec(n.div_ceil(2)); 2],
                odd: vec![rec(n / 2); 2],
                samples: n,
                ranges: vec![SampleRange { seed, first, end }],
                nonfinite: 1,
                truncated: 2,
                skipped: 3,
            },
        }
    }

    fn bytes(s: &State) -> Vec<u8> {
        let mut out = Vec::new();
        s.write_to(&mut out).unwrap();
        out
    }

    #[test]
    fn round_trips_exactly() {
        let s = state(3, 8, 20, 0.3);
        assert_eq!(State::from_bytes(&bytes(&s)).unwrap(), s);
    }

    #[test]
    fn refuses_truncated_damaged_foreign_and_other_versions() {
        let good = bytes(&state(3, 0, 4, 0.5));
        let err = |b: &[u8]| State::from_bytes(b).unwrap_err();
        assert!(
            err(&good[..good.len() - 1]).contains("truncated"),
            "{}",
            err(&good[..good.len() - 1])
        );
        assert!(err(&good[..40]).contains("truncated"));
        let mut flipped = good.clone();
        flipped[HEAD + RANGE + COUNTERS + 2] ^= 1;
        assert!(err(&flipped).contains("checksum"));
        assert!(err(b"P6 not a state at all").contains("not a caustica state"));
        let mut v2 = good.clone();
        v2[16] = 2;
        assert!(err(&v2).contains("version 2"));
    }

    #[test]
    fn merge_weights_by_count_and_joins_ranges() {
        // 4 samples of mean 1 and 12 of mean 3 (even 2 + 6, odd 2 + 6):
        // the merged mean is (4·1 + 12·3)/16 = 2.5 in both halves.
        let parts = [
            (PathBuf::from("a"), state(5, 0, 4, 1.0)),
            (PathBuf::from("b"), state(5, 4, 16, 3.0)),
        ];
        let m = merge(&parts).unwrap();
        assert_eq!(m.acc.samples, 16);
        assert_eq!(
            m.acc.ranges,
            vec![SampleRange {
                seed: 5,
                first: 0,
                end: 16
            }]
        );
        assert_eq!(m.acc.even[0].count, 8);
        assert_eq!(m.acc.odd[1].count, 8);
        assert_eq!(m.acc.even[0].mean, [2.5, 5.0, 1.0]);
        assert_eq!(m.acc.nonfinite, 2);
    }

    #[test]
    fn merge_refuses_overlap_and_other_scenes() {
        let a = (PathBuf::from("a.state"), state(5, 0, 8, 1.0));
        let b = (PathBuf::from("b.state"), state(5, 4, 12, 1.0));
        let e = merge(&[a.clone(), b]).unwrap_err().to_string();
        assert!(
            e.contains("b.state") && e.contains("overlaps") && e.contains("a.state"),
            "{e}"
        );
        // Another seed's same indices are other samples: fine.
        assert!(merge(&[a.clone(), (PathBuf::from("c"), state(6, 0, 8, 1.0))]).is_ok());
        let mut other = state(6, 0, 8, 1.0);
        other.fingerprint[0] = 0;
        let e = merge(&[a, (PathBuf::from("d.state"), other)]).unwrap_err().to_string();
        assert!(e.contains("d.state") && e.contains("another scene"), "{e}");
    }
}
