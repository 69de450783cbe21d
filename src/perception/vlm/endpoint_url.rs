//! Endpoint URLs as they may be printed: a credential in a URL (`http://user:key@host`,
//! `...?key=sk-...`) ends up in logs, error lines and reports, so a URL is only ever shown
//! with its user information and query values hidden, and a URL that carries a credential
//! is refused with a pointer to `api_key_env`.

/// Query parameters that hold credentials in the APIs people point signnav at.
const CREDENTIAL_PARAMETERS: [&str; 9] = [
    "key",
    "api_key",
    "apikey",
    "api-key",
    "token",
    "access_token",
    "password",
    "secret",
    "sig",
];

/// `(scheme://, authority, rest)` of a URL, the authority without its path.
fn split_authority(url: &str) -> (&str, &str, &str) {
    let Some(scheme_end) = url.find("://").map(|i| i + 3) else {
        return ("", "", url);
    };
    let after = &url[scheme_end..];
    let end = after.find(['/', '?', '#']).unwrap_or(after.len());
    (&url[..scheme_end], &after[..end], &after[end..])
}

/// The URL with any `user:password@` and every query value replaced by `***`, and any
/// fragment dropped.
pub fn redacted(url: &str) -> String {
    let (scheme, authority, rest) = split_authority(url);
    let host = match authority.rfind('@') {
        Some(at) => format!("***@{}", &authority[at + 1..]),
        None => authority.to_string(),
    };
    let rest = rest.split('#').next().unwrap_or_default();
    let (path, query) = match rest.split_once('?') {
        Some((path, query)) => (path, Some(query)),
        None => (rest, None),
    };
    let mut shown = format!("{scheme}{host}{path}");
    if let Some(query) = query {
        let hidden: Vec<String> = query
            .split('&')
            .map(|pair| match pair.split_once('=') {
                Some((name, _)) => format!("{name}=***"),
                None => pair.to_string(),
            })
            .collect();
        shown.push('?');
        shown.push_str(&hidden.join("&"));
    }
    shown
}

/// Where a URL carries a credential, if it does: user information, or a query value
/// named like a key.
pub fn credential_in(url: &str) -> Option<&'static str> {
    let (_, authority, rest) = split_authority(url);
    if authority.contains('@') {
        return Some("a user name or password before the host");
    }
    let query = rest.split('#').next()?.split_once('?')?.1;
    query
        .split('&')
        .filter_map(|pair| pair.split_once('=').map(|(name, _)| name))
        .any(|name| {
            CREDENTIAL_PARAMETERS
                .iter()
                .any(|c| name.eq_ignore_ascii_case(c))
        })
        .then_some("a key in the query")
}

/// `(path part, "?query" or "")` of a URL, so a path can be added before the query.
pub fn split_query(url: &str) -> (&str, &str) {
    let without_fragment = url.split('#').next().unwrap_or_default();
    match without_fragment.find('?') {
        Some(q) => (&without_fragment[..q], &without_fragment[q..]),
        None => (without_fragment, ""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn credentials_are_hidden_and_found() {
        assert_eq!(
            redacted("http://user:sk-123@host:8080/v1?key=sk-456&alt=json#x"),
            "http://***@host:8080/v1?key=***&alt=***"
        );
        assert_eq!(redacted("https://host/v1"), "https://host/v1");
        assert!(credential_in("http://user:sk-1@host/v1").is_some());
        assert!(credential_in("http://host/v1?KEY=sk-1").is_some());
        assert!(credential_in("http://host/v1?api-version=2024-02-01").is_none());
        assert!(credential_in("http://127.0.0.1:9/v1").is_none());
        assert_eq!(
            split_query("http://h/v1?api-version=1"),
            ("http://h/v1", "?api-version=1")
        );
    }

    proptest! {
        /// Whatever the URL, no part of its user information or query values survives.
        #[test]
        fn no_secret_survives(
            user in "[a-z]{1,8}", secret in "[A-Za-z0-9]{12,20}", host in "[a-z]{3,8}"
        ) {
            for url in [
                format!("http://{user}:{secret}@{host}/v1"),
                format!("https://{host}/v1?key={secret}"),
                format!("https://{host}/v1?a=1&token={secret}#frag"),
            ] {
                prop_assert!(!redacted(&url).contains(&secret), "{}", url);
                prop_assert!(credential_in(&url).is_some());
            }
        }
    }
}
