//! The readers fed random bytes and broken copies of the golden files and examples —
//! truncated, bytes flipped, lines deleted or swapped, numbers replaced by awkward ones:
//! never a panic, and whatever they accept writes and reads back as the same plan.

mod common;

use common::{assert_same, data, examples};
use missions::{plan_file, read_text, wpl};
use proptest::prelude::*;

/// Every text the mutations start from.
fn seeds() -> Vec<String> {
    let mut out = vec![data("survey_fence_rally.plan"), data("mavproxy.waypoints")];
    out.extend(examples().into_iter().map(|(_, text)| text));
    out
}

/// Numbers a reader must cope with, in place of any number in a file.
const AWKWARD: [&str; 16] = [
    "0",
    "-0",
    "-1",
    "1",
    "2",
    "65535",
    "65536",
    "4294967297",
    "1e309",
    "-1e309",
    "1e-320",
    "NaN",
    "nan",
    "inf",
    "3.5",
    "99999999999999999999",
];

/// One way to break a file.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(usize),
    Flip(Vec<(usize, u8)>),
    DeleteLines(Vec<usize>),
    SwapLines(usize, usize),
    ReplaceNumbers(Vec<(usize, usize)>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let any = 0..usize::MAX;
    prop_oneof![
        any.clone().prop_map(Mutation::Truncate),
        prop::collection::vec((any.clone(), 1..=255u8), 1..8).prop_map(Mutation::Flip),
        prop::collection::vec(any.clone(), 1..4).prop_map(Mutation::DeleteLines),
        (any.clone(), any.clone()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        prop::collection::vec((any, 0..AWKWARD.len()), 1..4).prop_map(Mutation::ReplaceNumbers),
    ]
}

/// Where each number starts and ends in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let j = i
                + 1
                + b[i + 1..]
                    .iter()
                    .take_while(|c| {
                        c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'-' | b'+')
                    })
                    .count();
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, m: &Mutation) -> Vec<u8> {
    let bytes = text.as_bytes();
    match m {
        Mutation::Truncate(at) => bytes[..at % (bytes.len() + 1)].to_vec(),
        Mutation::Flip(flips) => {
            let mut b = bytes.to_vec();
            for (at, x) in flips {
                let n = b.len();
                b[at % n] ^= x;
            }
            b
        }
        Mutation::DeleteLines(which) => {
            let mut lines: Vec<&str> = text.lines().collect();
            for w in which {
                if !lines.is_empty() {
                    lines.remove(w % lines.len());
                }
            }
            lines.join("\n").into_bytes()
        }
        Mutation::SwapLines(a, b) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let n = lines.len();
            lines.swap(a % n, b % n);
            lines.join("\n").into_bytes()
        }
        Mutation::ReplaceNumbers(which) => {
            let spans = numbers(text);
            let mut chosen: Vec<(usize, usize, &str)> = which
                .iter()
                .map(|(w, k)| {
                    let (s, e) = spans[w % spans.len()];
                    (s, e, AWKWARD[*k])
                })
                .collect();
            chosen.sort_by_key(|c| std::cmp::Reverse(c.0));
            chosen.dedup_by_key(|c| c.0);
            let mut s = text.to_string();
            for (start, end, with) in chosen {
                s.replace_range(start..end, with);
            }
            s.into_bytes()
        }
    }
}

/// Reads `bytes` as a file; whatever is accepted must write and read back unchanged.
fn read_any(bytes: &[u8]) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(bytes);
    let Ok((plan, _)) = read_text(&text, "fuzzed") else {
        return Ok(());
    };
    let again = if text.trim_start().starts_with('{') {
        plan_file::write_plan(&plan).map_err(|e| TestCaseError::fail(e.to_string()))?
    } else {
        wpl::write(&plan)
    };
    let (back, _) =
        read_text(&again, "again").map_err(|e| TestCaseError::fail(format!("{e}\n{again}")))?;
    assert_same(&back, &plan, &again);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn broken_copies_of_real_files_never_panic(seed in 0..7usize, m in mutation()) {
        let seeds = seeds();
        let text = &seeds[seed % seeds.len()];
        read_any(&apply(text, &m))?;
    }

    #[test]
    fn random_bytes_never_panic(
        start in prop::sample::select(vec!["", "{", "QGC WPL 110\n", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t488\t1\n"]),
        bytes in prop::collection::vec(any::<u8>(), 0..600),
    ) {
        let mut all = start.as_bytes().to_vec();
        all.extend(bytes);
        read_any(&all)?;
    }
}

#[test]
fn the_number_finder_finds_what_the_mutations_replace() {
    let spans = numbers("{\"a\": -12.5e3, \"b\": [1, 2]}\n3\t0\tx1");
    let text = "{\"a\": -12.5e3, \"b\": [1, 2]}\n3\t0\tx1";
    let found: Vec<&str> = spans.iter().map(|&(s, e)| &text[s..e]).collect();
    assert_eq!(found, ["-12.5e3", "1", "2", "3", "0"]);
}
