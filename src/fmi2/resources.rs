//! fmuResourceLocation of fmi2Instantiate (FMI 2.0 section 2.1.5): the URI of the folder where the
//! importer unpacked the FMU's `resources/`. Only a `file:` URI (RFC 8089) names a folder this
//! process can read.

use std::path::PathBuf;

/// The folder a `file:` URI names: `file:///path`, `file://localhost/path` and `file:/path`, with
/// `%XX` escapes decoded (RFC 3986 section 2.1) and a Windows drive (`file:///C:/...`) kept as
/// `C:/...`. `None` for another scheme, a remote host, a bad escape or a path that is not UTF-8.
#[must_use]
pub fn resource_folder(location: &str) -> Option<PathBuf> {
    let scheme_len = "file:".len();
    if location.len() < scheme_len || !location[..scheme_len].eq_ignore_ascii_case("file:") {
        return None;
    }
    let rest = &location[scheme_len..];
    let path = match rest.strip_prefix("//") {
        // an authority: empty or localhost
        Some(authority_and_path) => {
            let slash = authority_and_path.find('/')?;
            let host = &authority_and_path[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            &authority_and_path[slash..]
        }
        None if rest.starts_with('/') => rest,
        None => return None,
    };
    let decoded = percent_decode(path)?;
    let bytes = decoded.as_bytes();
    // "/C:/..." is the drive C: of a Windows path
    let path = if bytes.len() >= 3 && bytes[0] == b'/' && bytes[1].is_ascii_alphabetic() && bytes[2] == b':' {
        &decoded[1..]
    } else {
        &decoded[..]
    };
    Some(PathBuf::from(path))
}

fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let value = u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?;
            out.push(value);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_give_their_folder() {
        let cases = [
            ("file:///tmp/fmu/resources", Some("/tmp/fmu/resources")),
            ("file:///tmp/a%20b/resources/", Some("/tmp/a b/resources/")),
            ("FILE://localhost/tmp/x", Some("/tmp/x")),
            ("file:/tmp/x", Some("/tmp/x")),
            ("file:///C:/Users/x/resources", Some("C:/Users/x/resources")),
            ("file://server/share/x", None),
            ("http://example.com/x", None),
            ("file:relative/x", None),
            ("file:///tmp/bad%zzescape", None),
            ("file:///tmp/cut%2", None),
            ("", None),
        ];
        for (uri, expected) in cases {
            assert_eq!(resource_folder(uri), expected.map(PathBuf::from), "{uri}");
        }
    }
}
