//! Per-instance contract keys: `ID[attr=value, ...]` selects the nodes with
//! that ID whose attributes (ports, `name`) have those values, so that two
//! `IsBatteryLow` with `min_battery="0.5"` and `"0.2"` can answer
//! differently in the same instant. A plain `ID` key selects every node
//! with the ID; where several keys select a node, the one naming the most
//! attributes wins.

use super::Node;

/// A parsed contract key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Selector {
    /// The node ID.
    pub id: String,
    /// `(attribute, value)` pairs, all of which must match (none: every
    /// node with the ID).
    pub attributes: Vec<(String, String)>,
}

impl Selector {
    /// Parse `key`: `ID` or `ID[attr=value, ...]` (values compared as
    /// written, spaces around them trimmed).
    pub fn parse(key: &str) -> Result<Selector, String> {
        let Some(open) = key.find('[') else {
            if key.contains(']') {
                return Err(format!("contract key \"{key}\": `]` without `[`"));
            }
            return Ok(Selector {
                id: key.to_string(),
                attributes: Vec::new(),
            });
        };
        let bad = |why: &str| {
            Err(format!(
                "contract key \"{key}\": {why} (write ID[attribute=value, ...])"
            ))
        };
        let Some(inner) = key[open + 1..].strip_suffix(']') else {
            return bad("it must end with `]`");
        };
        let id = &key[..open];
        if id.trim().is_empty() {
            return bad("no node ID before `[`");
        }
        // (The lowering finds a leaf's instance keys by the prefix `ID[`.)
        if id.trim() != id {
            return bad("no space around the node ID");
        }
        let mut attributes = Vec::new();
        for pair in inner.split(',') {
            let Some((a, v)) = pair.split_once('=') else {
                return bad(&format!("\"{}\" is not attribute=value", pair.trim()));
            };
            let (a, v) = (a.trim(), v.trim());
            if a.is_empty() || a.contains(['[', ']']) || v.contains(['[', ']']) {
                return bad(&format!("\"{}\" is not attribute=value", pair.trim()));
            }
            if attributes.iter().any(|(b, _): &(String, String)| b == a) {
                return bad(&format!("attribute \"{a}\" given twice"));
            }
            attributes.push((a.to_string(), v.to_string()));
        }
        Ok(Selector {
            id: id.to_string(),
            attributes,
        })
    }

    /// Whether `node` (with this ID) has every attribute value.
    pub fn matches(&self, node: &Node) -> bool {
        self.attributes
            .iter()
            .all(|(a, v)| node.attribute(a).map(str::trim) == Some(v.as_str()))
    }
}

/// The node ID a contract key is for (`IsBatteryLow` for
/// `IsBatteryLow[min_battery=0.2]`).
pub fn base(key: &str) -> &str {
    key.split_once('[').map_or(key, |(id, _)| id)
}

/// The prefix every instance key of node ID `id` starts with.
pub fn instance_prefix(id: &str) -> String {
    format!("{id}[")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_or_say_what_is_wrong() {
        let s = Selector::parse("IsBatteryLow[min_battery=0.2, name = Low]").unwrap();
        assert_eq!(s.id, "IsBatteryLow");
        assert_eq!(
            s.attributes,
            [
                ("min_battery".to_string(), "0.2".to_string()),
                ("name".to_string(), "Low".to_string())
            ]
        );
        assert_eq!(Selector::parse("Wait").unwrap().attributes, []);
        for bad in [
            "Wait[",
            "Wait[x]",
            "[x=1]",
            "Wait[x=1",
            "Wait]",
            "W[a=1,a=2]",
            "W[=1]",
            "Wait [x=1]",
        ] {
            assert!(Selector::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(base("IsBatteryLow[min_battery=0.2]"), "IsBatteryLow");
        assert_eq!(base("Wait"), "Wait");
    }
}
