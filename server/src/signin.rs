//! The studio's local sign-in, as notebook servers do it. On start, a server bound to a
//! loopback address makes a one-time token for the local admin (the user the first
//! start created), prints the studio URL carrying it and writes that URL to
//! `DATA/sign-in.url` (mode 0600: this OS user only). The page, opened at the URL,
//! posts the token to `POST /studio/sign-in` ([`crate::api::signin`]) and gets a new
//! key of that user. The token is stored hashed, works once, expires after
//! `--signin-ttl-ms` (10 minutes), and every start ends the tokens of the one before.
//!
//! Why a token and no header check: any process of any OS user can reach a loopback
//! port and forge any header; only the one who started the server can read its stdout
//! or the 0600 file. The token rides in the URL's fragment (`/#signin=…`), which the
//! browser never sends to the server nor puts in a Referer; the page drops it from the
//! address bar before posting it.
//!
//! A server bound to another address offers no sign-in link (there, hand out keys).

use std::net::SocketAddr;
use std::path::PathBuf;

use crate::config::Config;
use crate::store::Store;
use crate::store::users::Role;

/// The name of the local admin that the first start creates (`main.rs`).
pub const LOCAL_ADMIN: &str = "admin";

/// Where the current sign-in URL is written.
pub fn url_file(cfg: &Config) -> PathBuf {
    cfg.data.join("sign-in.url")
}

/// Whether a server bound to `bind` offers local sign-in: loopback only.
pub fn offered(bind: SocketAddr) -> bool {
    bind.ip().is_loopback()
}

/// At start: ends the old links and, on a loopback bind, makes a new one, writes it to
/// [`url_file`] and returns it. `addr` is the bound address (the port is known).
pub async fn issue(store: &Store, cfg: &Config, addr: SocketAddr) -> anyhow::Result<Option<String>> {
    let path = url_file(cfg);
    let _ = std::fs::remove_file(&path);
    if !offered(cfg.bind) {
        return Ok(None);
    }
    // Only a loopback server offers the link, and a restart makes the old one void. (A
    // replica of a shared store that binds elsewhere leaves the tokens alone.)
    store.clear_signin_tokens().await?;
    let Some(admin) = store.user_by_name(LOCAL_ADMIN).await?.filter(|u| u.role == Role::Admin) else {
        return Ok(None);
    };
    let token = store.create_signin_token(&admin.id, cfg.signin_ttl_ms as i64).await?;
    let url = format!("http://{addr}/#signin={token}");
    crate::private_file::write(&path, &url)?;
    Ok(Some(url))
}

/// How long a link lives, in words ("10 minutes").
pub fn lifetime(ttl_ms: u64) -> String {
    match ttl_ms / 1000 {
        0 => format!("{ttl_ms} ms"),
        s @ 1..120 => format!("{s} seconds"),
        s => format!("{} minutes", s / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_binds_offer_a_link() {
        for bind in ["127.0.0.1:8080", "[::1]:0", "127.0.0.2:1"] {
            assert!(offered(bind.parse().unwrap()), "{bind}");
        }
        for bind in ["0.0.0.0:8080", "[::]:8080", "192.168.1.2:80"] {
            assert!(!offered(bind.parse().unwrap()), "{bind}");
        }
    }

    #[test]
    fn the_lifetime_reads_as_people_say_it() {
        assert_eq!(lifetime(600_000), "10 minutes");
        assert_eq!(lifetime(30_000), "30 seconds");
        assert_eq!(lifetime(300), "300 ms");
    }
}
