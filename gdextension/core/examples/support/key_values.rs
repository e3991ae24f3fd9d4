//! The `key=value` arguments the examples take after their positional ones.

/// Numbers by key, as given on the command line.
pub struct KeyValues(Vec<(String, f64)>);

impl KeyValues {
    /// Parses each argument as `key=number`, panicking with what it expected otherwise.
    pub fn parse(args: &[String]) -> Self {
        KeyValues(
            args.iter()
                .map(|a| {
                    let (key, value) = a.split_once('=').expect("key=value");
                    (key.to_owned(), value.parse().expect("a number"))
                })
                .collect(),
        )
    }

    /// The value given for `key`, if any.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == key).map(|a| a.1)
    }

    /// The value given for `key`, or `default`.
    pub fn or(&self, key: &str, default: f64) -> f64 {
        self.get(key).unwrap_or(default)
    }
}
