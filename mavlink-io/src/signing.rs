//! MAVLink 2 message signing for one link: sign what we send, check what arrives.
//!
//! Policy (SPEC §4): with a key set, every outgoing frame is signed, and an arriving frame
//! is accepted when its signature verifies, or when it is an unsigned HEARTBEAT or
//! RADIO_STATUS (so a GCS without the key still sees the link). Everything else is dropped.

use mavlink::{MAVLinkV2MessageRaw, SigningConfig, SigningData};

/// HEARTBEAT and RADIO_STATUS: the messages MAVLink lets through unsigned on a signed link.
const UNSIGNED_ALLOWED: [u32; 2] = [0, 109];

/// A signing key and the replay state that goes with it.
pub struct Signing {
    key: [u8; 32],
    data: SigningData,
}

/// How a frame fared against the link's signing policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SignatureCheck {
    /// Signed with our key, and newer than the last frame of its stream.
    Valid,
    /// Unsigned, and of a kind allowed unsigned.
    AllowedUnsigned,
    /// Unsigned (or MAVLink 1) and not allowed.
    Unsigned,
    /// Signed, but the signature or its timestamp does not check.
    Invalid,
}

impl Signing {
    /// Signing with `key`; `link_id` goes into every signature we write.
    pub fn new(key: [u8; 32], link_id: u8) -> Self {
        // sign_outgoing = true; allow_unsigned = false: the crate's allow_unsigned would let
        // every unsigned frame through, so the HEARTBEAT/RADIO_STATUS exception is ours.
        let config = SigningConfig::new(key, link_id, true, false);
        Self {
            key,
            data: SigningData::from_config(config),
        }
    }

    /// The secret key (the crate's `SigningConfig` has no getter for it).
    pub fn key(&self) -> &[u8; 32] {
        &self.key
    }

    /// Signs a frame serialized with `serialize_message_for_signing`.
    pub(crate) fn sign(&self, raw: &mut MAVLinkV2MessageRaw) {
        self.data.sign_message(raw);
    }

    /// Checks one CRC-valid frame (`bytes` from its start marker to its end).
    pub(crate) fn check(&self, bytes: &[u8], msg_id: u32, signed: bool) -> SignatureCheck {
        if !signed {
            return if UNSIGNED_ALLOWED.contains(&msg_id) {
                SignatureCheck::AllowedUnsigned
            } else {
                SignatureCheck::Unsigned
            };
        }
        let mut raw = MAVLinkV2MessageRaw::new();
        let Some(dst) = raw.as_mut_slice().get_mut(..bytes.len()) else {
            return SignatureCheck::Invalid;
        };
        dst.copy_from_slice(bytes);
        if self.data.verify_signature(&raw) {
            SignatureCheck::Valid
        } else {
            SignatureCheck::Invalid
        }
    }
}

impl std::fmt::Debug for Signing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never print the secret.
        f.write_str("Signing { .. }")
    }
}

/// Parses a 32-byte key written as 64 hex digits (what `--signing-key HEX` takes).
pub fn parse_key_hex(hex: &str) -> Result<[u8; 32], crate::LinkError> {
    let hex = hex.trim();
    let digits = hex.as_bytes();
    if digits.len() != 64 {
        return Err(crate::LinkError::BadKey);
    }
    let mut key = [0u8; 32];
    for (byte, pair) in key.iter_mut().zip(digits.chunks_exact(2)) {
        let text = std::str::from_utf8(pair).map_err(|_| crate::LinkError::BadKey)?;
        *byte = u8::from_str_radix(text, 16).map_err(|_| crate::LinkError::BadKey)?;
    }
    Ok(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_key_parses_and_rejects() {
        let key = parse_key_hex(&"0a".repeat(32)).expect("valid key");
        assert_eq!(key, [10u8; 32]);
        assert!(parse_key_hex("0a").is_err());
        assert!(parse_key_hex(&"zz".repeat(32)).is_err());
        assert!(parse_key_hex(&"é".repeat(32)).is_err());
    }
}
