//! Bearer tokens: who may bind where, and the constant-time check of a request.

use std::net::SocketAddr;

use anyhow::{bail, Result};
use subtle::ConstantTimeEq;

/// The token every request must carry, if any.
#[derive(Clone)]
pub struct Auth {
    token: Option<Vec<u8>>,
}

impl Auth {
    /// The policy for a server bound to `addr`: anything but loopback needs a token;
    /// loopback may run without one, but a token given is required everywhere.
    pub fn new(addr: &SocketAddr, token: Option<String>) -> Result<Self> {
        let token = token.filter(|t| !t.is_empty());
        if token.is_none() && !addr.ip().is_loopback() {
            bail!(
                "--addr {addr} is not a loopback address: a bearer token is required \
                 (--token TOKEN or the environment variable SOND_TOKEN)"
            );
        }
        Ok(Self {
            token: token.map(String::into_bytes),
        })
    }

    /// Whether requests must carry the token.
    pub fn required(&self) -> bool {
        self.token.is_some()
    }

    /// Whether a request with this `Authorization` header value may pass.
    pub fn allows(&self, header: Option<&str>) -> bool {
        let Some(expected) = &self.token else {
            return true;
        };
        let given = header
            .and_then(|h| h.strip_prefix("Bearer "))
            .map(str::trim)
            .unwrap_or("");
        constant_time_eq(given.as_bytes(), expected)
    }
}

/// `a == b` in a time that depends on the lengths only, never on where they differ
/// (subtle's `ConstantTimeEq`; unequal lengths are unequal, which reveals only the length).
pub fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    bool::from(a.ct_eq(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_time_eq_is_equality() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(constant_time_eq(b"", b""));
        assert!(!constant_time_eq(b"secreT", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secret2"));
        assert!(!constant_time_eq(b"secret2", b"secret"));
        assert!(!constant_time_eq(b"", b"secret"));
        // a prefix padded with zero bytes is not the token
        assert!(!constant_time_eq(b"sec\0\0\0", b"sec"));
    }

    #[test]
    fn a_public_address_needs_a_token_and_loopback_does_not() {
        let public: SocketAddr = "0.0.0.0:8700".parse().unwrap();
        let local: SocketAddr = "127.0.0.1:8700".parse().unwrap();
        assert!(Auth::new(&public, None).is_err());
        assert!(Auth::new(&public, Some(String::new())).is_err());
        assert!(Auth::new(&public, Some("t".into())).is_ok());
        let open = Auth::new(&local, None).unwrap();
        assert!(open.allows(None));
        let closed = Auth::new(&local, Some("t0k".into())).unwrap();
        assert!(closed.allows(Some("Bearer t0k")));
        assert!(!closed.allows(Some("Bearer t0K")));
        assert!(!closed.allows(Some("t0k")));
        assert!(!closed.allows(None));
    }
}
