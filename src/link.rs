//! Design links: a design as the fragment of a URL, so that a paper, a slide or an issue can
//! point at exactly the robot it talks about, e.g.
//! `…#feet.mu=0.3&phi_l=100&phi_r=200&gait=left&camera=iso`.
//!
//! The fragment holds every parameter that differs from the defaults (as `section.key=value`,
//! the `--set` syntax, read by the same parameter table with the same messages) and every
//! tolerance that differs from its default (`tolerance.feet.mu=20%25`, the `%` escaped), then the
//! servo angles `phi_l`, `phi_r` (degrees), the `gait` and the `camera` preset. Numbers are
//! written in their shortest exact form, so every value reads back exactly. Pure: text in,
//! text out.

use crate::model::params::{Field, PARAMS, ParamError, Params, fmt_num, normalise_key};
use crate::model::robot::{Gait, Robot};
use crate::scene::camera::CameraPreset;

/// What a link holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub params: Params,
    /// Servo angles φL, φR, degrees.
    pub phi_deg: [f64; 2],
    pub gait: Gait,
    pub camera: CameraPreset,
}

impl Default for Link {
    /// The one default view, of the window, the page and a link that names nothing: the
    /// inputs' defaults (servos at rest, the left gait) and the views' camera.
    fn default() -> Self {
        let inputs = crate::analysis::Inputs::default();
        Link {
            params: inputs.params,
            phi_deg: [inputs.phi_l_deg, inputs.phi_r_deg],
            gait: inputs.gait,
            camera: CameraPreset::DEFAULT,
        }
    }
}

/// A refused link: the key at fault (a parameter's `section.key`, `phi_l`, `phi_r`, `gait`,
/// `camera`, or `link` for the link as a whole) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("design link: {message}")]
pub struct LinkError {
    pub key: String,
    pub message: String,
}

/// Where the site is served by default (`web/serve.sh`); the window's "Copy link" uses it.
pub const DEFAULT_BASE: &str = "http://localhost:8000/";

/// The keys a link has besides the parameters.
const VIEW_KEYS: [&str; 4] = ["phi_l", "phi_r", "gait", "camera"];

/// The longest fragment a design link may have, bytes: every parameter changed, written out in
/// full, takes about 1 kB.
pub const MAX_FRAGMENT_BYTES: usize = 16 * 1024;

/// Characters written as they are; everything else is percent-encoded (UTF-8 bytes).
fn plain(c: char) -> bool {
    c.is_ascii_alphanumeric() || "-._~,:[]".contains(c)
}

fn encode_text(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if plain(c) {
            out.push(c);
        } else {
            let mut buf = [0u8; 4];
            for b in c.encode_utf8(&mut buf).bytes() {
                out.push_str(&format!("%{b:02X}"));
            }
        }
    }
    out
}

/// Percent-decodes `s`; None where an escape is malformed or the bytes are not UTF-8.
fn decode_text(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'%' => {
                let hex = s.get(i + 1..i + 3)?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                i += 3;
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            b => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

/// The parameters of `p` that differ from the defaults, as `section.key=value` (the `--set`
/// syntax), in the table's order, then the tolerances that differ from theirs, as
/// `tolerance.section.key=spread`.
pub fn changed_parameters(p: &Params) -> Vec<String> {
    let d = Params::defaults();
    PARAMS
        .iter()
        .filter_map(|spec| {
            let value = match spec.field {
                Field::Order { get, .. } => {
                    let (now, was) = (get(p), get(&d));
                    (now != was).then(|| {
                        let items: Vec<String> = now.iter().map(|c| c.to_string()).collect();
                        format!("[{}]", items.join(","))
                    })?
                }
                _ => {
                    let (now, was) = (spec.get(p)?, spec.get(&d)?);
                    (now.to_bits() != was.to_bits()).then(|| fmt_num(now))?
                }
            };
            Some(format!("{}={value}", spec.name()))
        })
        .chain(p.tolerance.changed())
        .collect()
}

/// The fragment of `link` (without the `#`).
pub fn fragment(link: &Link) -> String {
    let mut parts: Vec<String> = changed_parameters(&link.params)
        .iter()
        .map(|kv| {
            let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
            format!("{k}={}", encode_text(v))
        })
        .collect();
    parts.push(format!("phi_l={}", fmt_num(link.phi_deg[0])));
    parts.push(format!("phi_r={}", fmt_num(link.phi_deg[1])));
    parts.push(format!("gait={}", link.gait.name()));
    parts.push(format!("camera={}", link.camera.name()));
    parts.join("&")
}

/// The whole URL: `base` (without a fragment) and the fragment of `link`.
pub fn url(base: &str, link: &Link) -> String {
    let base = base.split('#').next().unwrap_or(base);
    format!("{base}#{}", fragment(link))
}

/// Reads a link: a whole URL (what follows its `#`) or a fragment alone, with or without the
/// `#`. Keys may come in any order, each once; what is left out keeps its default (an empty
/// fragment is the default design). The parameters are checked by the parameter table, the
/// servo angles against the design's range.
pub fn parse(text: &str) -> Result<Link, LinkError> {
    let refuse = |key: &str, message: String| LinkError {
        key: key.to_string(),
        message,
    };
    let text = text.trim();
    let frag = match text.split_once('#') {
        Some((_, f)) => f,
        None if text.contains("://") => "",
        None => text,
    };
    if frag.len() > MAX_FRAGMENT_BYTES {
        return Err(refuse(
            "link",
            format!(
                "the link's fragment is {} bytes; a design link is at most {MAX_FRAGMENT_BYTES}",
                frag.len()
            ),
        ));
    }
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut view: Vec<(String, String)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for part in frag.split('&').filter(|p| !p.is_empty()) {
        let (k, v) = part.split_once('=').unwrap_or((part, ""));
        let key = decode_text(k).ok_or_else(|| {
            refuse(
                "link",
                format!(
                    "{}: a malformed %-escape in the key",
                    crate::escape::shown(part)
                ),
            )
        })?;
        let value = decode_text(v).ok_or_else(|| {
            refuse(
                &key,
                format!(
                    "{} = {}: a malformed %-escape in the value",
                    crate::escape::shown(&key),
                    crate::escape::shown(v)
                ),
            )
        })?;
        // One spelling per key (`feet.mu` and `feet.mu%20` are one key), each given once.
        let key = normalise_key(&key);
        if !seen.insert(key.clone()) {
            return Err(refuse(
                &key,
                format!("{} is given twice", crate::escape::shown(&key)),
            ));
        }
        if VIEW_KEYS.contains(&key.as_str()) {
            view.push((key, value));
        } else {
            sets.push((key, value));
        }
    }
    let args: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let params = Params::load(None, &args).map_err(|e| refuse(&error_key(&e), e.to_string()))?;
    let mut link = Link {
        params,
        ..Link::default()
    };
    let robot = Robot::new(&link.params);
    for (key, value) in &view {
        match key.as_str() {
            "phi_l" | "phi_r" => {
                let deg = crate::model::number::parse(value).map_err(|e| {
                    refuse(key, format!("{key}: expected a number of degrees: {e}"))
                })?;
                robot
                    .servo_rad(key, deg)
                    .map_err(|e| refuse(key, e.to_string()))?;
                link.phi_deg[usize::from(key == "phi_r")] = deg;
            }
            "gait" => {
                link.gait = Gait::from_name(value).ok_or_else(|| {
                    refuse(
                        key,
                        format!(
                            "gait = {}: expected forward, left or right",
                            crate::escape::shown(value)
                        ),
                    )
                })?;
            }
            _ => {
                link.camera = CameraPreset::ALL
                    .into_iter()
                    .find(|c| c.name() == value)
                    .ok_or_else(|| {
                        refuse(
                            key,
                            format!(
                                "camera = {}: expected top, iso or side",
                                crate::escape::shown(value)
                            ),
                        )
                    })?;
            }
        }
    }
    Ok(link)
}

/// The key a parameter error is about.
fn error_key(e: &ParamError) -> String {
    match e {
        ParamError::SetSyntax { arg, .. } => arg.split_once('=').map_or(arg.as_str(), |(k, _)| k),
        _ => {
            return e
                .fields()
                .into_iter()
                .next()
                .unwrap_or_else(|| "link".into());
        }
    }
    .trim()
    .to_string()
}
