//! Addresses in a config: `HOST:PORT` where HOST is an IP address or a host name.
//!
//! Host names are resolved with the standard library ([`std::net::ToSocketAddrs`]: the
//! system resolver, `/etc/hosts` included) once, when a config is built
//! ([`RunConfig::load`](crate::RunConfig::load) and the text constructors), and only for
//! the addresses the run uses: `launch.live` unless it is `"off"`, `mocap.natnet_server`
//! when `mocap.source = "natnet"`. The key then holds the address it resolved to (the first
//! IPv4 one, else the first), so the effective config of a run names the address every
//! process used. A name that does not resolve is an error naming the key.

use std::net::{SocketAddr, ToSocketAddrs};

use crate::ConfigError;

/// `value` split as `HOST:PORT` (an IPv6 host in brackets), `None` when it is not one.
pub(crate) fn split_host_port(value: &str) -> Option<(&str, u16)> {
    let (host, port) = value.trim().rsplit_once(':')?;
    let host = host.strip_prefix('[').and_then(|h| h.strip_suffix(']')).unwrap_or(host);
    let host_ok = !host.is_empty() && !host.contains(char::is_whitespace);
    host_ok.then_some(())?;
    Some((host, port.parse().ok()?))
}

/// What `value` (`HOST:PORT`) resolves to: itself when it is an address, else the first
/// IPv4 address of the host name (or the first address, when `ipv4_only` is false and
/// there is no IPv4 one). Errors name `key`.
pub(crate) fn resolve(key: &str, value: &str, ipv4_only: bool) -> Result<SocketAddr, ConfigError> {
    let bad = |why: String| ConfigError::invalid(key, format!("{value:?}"), why);
    if let Ok(addr) = value.trim().parse::<SocketAddr>() {
        return match addr {
            SocketAddr::V6(_) if ipv4_only => Err(bad("must be an IPv4 address or host name".into())),
            _ => Ok(addr),
        };
    }
    let Some((host, port)) = split_host_port(value) else {
        return Err(bad("must be HOST:PORT, an IP address or a host name and a port".into()));
    };
    let addrs: Vec<SocketAddr> = (host, port)
        .to_socket_addrs()
        .map_err(|e| bad(format!("the host name {host:?} does not resolve: {e}")))?
        .collect();
    let v4 = addrs.iter().find(|a| a.is_ipv4()).copied();
    match (v4, addrs.first()) {
        (Some(a), _) => Ok(a),
        (None, Some(_)) if ipv4_only => Err(bad(format!("the host name {host:?} has no IPv4 address"))),
        (None, Some(a)) => Ok(*a),
        (None, None) => Err(bad(format!("the host name {host:?} does not resolve to any address"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_port_syntax() {
        assert_eq!(split_host_port("localhost:8765"), Some(("localhost", 8765)));
        assert_eq!(split_host_port("[::1]:80"), Some(("::1", 80)));
        assert_eq!(split_host_port("motive"), None);
        assert_eq!(split_host_port(":80"), None);
        assert_eq!(split_host_port("motive:http"), None);
        assert_eq!(split_host_port("motive:70000"), None);
    }

    #[test]
    fn addresses_and_host_names() {
        assert_eq!(resolve("k", "10.0.0.1:1510", true).expect("ip"), "10.0.0.1:1510".parse().expect("addr"));
        let local = resolve("k", "localhost:8765", true).expect("localhost resolves");
        assert!(local.ip().is_loopback() && local.is_ipv4() && local.port() == 8765, "{local}");
        assert!(resolve("k", "[::1]:8765", true).is_err());
        assert!(resolve("k", "[::1]:8765", false).is_ok());
        // RFC 6761: `.invalid` never resolves.
        let e = resolve("mocap.natnet_server", "motive.invalid:1510", true).unwrap_err();
        assert_eq!(e.key(), Some("mocap.natnet_server"));
        assert!(e.to_string().contains("\"motive.invalid\" does not resolve"), "{e}");
    }
}
