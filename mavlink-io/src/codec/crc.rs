//! MAVLink's frame checksum: CRC-16/MCRF4XX ("X.25" in the MAVLink docs; polynomial 0x1021
//! reflected, initial value 0xFFFF, no final xor) over the frame after its start marker, then
//! the message's CRC_EXTRA byte.
//!
//! Table-driven, one lookup per byte. Every frame in and out is checked with it, so it runs
//! some thousand times per simulated second on each HIL and telemetry link; the `mavlink`
//! crate's own `calculate_crc` goes through a generic CRC engine at several times the cost.

/// The checksum of `bytes` followed by `extra` (the message's CRC_EXTRA).
pub fn x25(bytes: &[u8], extra: u8) -> u16 {
    let mut crc = INIT;
    for &b in bytes {
        crc = step(crc, b);
    }
    step(crc, extra)
}

const INIT: u16 = 0xFFFF;
/// 0x1021 bit-reversed: the reflected algorithm shifts right.
const POLY_REFLECTED: u16 = 0x8408;

#[inline(always)]
fn step(crc: u16, byte: u8) -> u16 {
    (crc >> 8) ^ TABLE[usize::from((crc as u8) ^ byte)]
}

/// The CRC of each byte value on its own (the register's low byte xor the input).
const TABLE: [u16; 256] = {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u16;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ POLY_REFLECTED
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_published_check_value() {
        // CRC-16/MCRF4XX of "123456789" is 0x6F91 (the catalogue's check value); with the
        // extra byte taken as the tenth input byte, the check covers "123456789" minus it.
        let mut crc = INIT;
        for &b in b"123456789" {
            crc = step(crc, b);
        }
        assert_eq!(crc, 0x6F91);
        assert_eq!(x25(b"12345678", b'9'), 0x6F91);
    }

    #[test]
    fn matches_the_mavlink_crate_on_many_inputs() {
        // A fixed pseudo-random sequence of lengths and bytes, every CRC_EXTRA value.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for extra in 0..=255u8 {
            let len = (next() % 300) as usize;
            let bytes: Vec<u8> = (0..len).map(|_| next() as u8).collect();
            assert_eq!(
                x25(&bytes, extra),
                mavlink::calculate_crc(&bytes, extra),
                "len {len}, extra {extra}"
            );
        }
    }
}
