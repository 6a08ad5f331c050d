//! Logging through the master's callback, filtered by the log categories the model declares
//! (`ModelInfo::log_categories`, written into `LogCategories` of modelDescription.xml). The
//! categories are the typed [`LogCategory`]: a misspelt category does not compile.
//!
//! A message is formatted only when its category is on: callers pass a closure.

use crate::status::Status;
pub use model_description::LogCategory;

/// Where the messages of one instance go: the shell forwards them to the master's
/// `fmi2CallbackLogger` (which adds the instance name and the component environment).
pub trait LogSink: Send {
    fn log(&self, status: Status, category: &str, message: &str);
}

impl<F: Fn(Status, &str, &str) + Send> LogSink for F {
    fn log(&self, status: Status, category: &str, message: &str) {
        self(status, category, message)
    }
}

/// The sink and the on/off switch of every declared category.
pub(crate) struct Logger {
    sink: Option<Box<dyn LogSink>>,
    /// The instance name, at the start of every message (many masters print only the message).
    prefix: String,
    categories: &'static [(LogCategory, &'static str)],
    /// Per category (indexed by `LogCategory as usize`): declared by the model and switched on.
    enabled: [bool; LogCategory::ALL.len()],
}

impl Logger {
    /// `logging_on` is the `loggingOn` argument of `fmi2Instantiate`: every category on, or only
    /// `logStatusError` (errors are reported unless the master switches them off explicitly).
    pub(crate) fn new(
        sink: Option<Box<dyn LogSink>>,
        instance_name: &str,
        categories: &'static [(LogCategory, &'static str)],
        logging_on: bool,
    ) -> Logger {
        let mut enabled = [false; LogCategory::ALL.len()];
        for (category, _) in categories {
            enabled[*category as usize] = logging_on || *category == LogCategory::StatusError;
        }
        Logger {
            sink,
            prefix: format!("{instance_name}: "),
            categories,
            enabled,
        }
    }

    /// Is a message of `category` passed to the master? A category the model does not declare
    /// is off, except `logStatusError` (errors are always reported then).
    pub(crate) fn enabled(&self, category: LogCategory) -> bool {
        if self.sink.is_none() {
            return false;
        }
        if self.declares(category) {
            self.enabled[category as usize]
        } else {
            category == LogCategory::StatusError
        }
    }

    fn declares(&self, category: LogCategory) -> bool {
        self.categories.iter().any(|(c, _)| *c == category)
    }

    /// Log the message made by `message` if `category` is on (else `message` is not called).
    pub(crate) fn log(
        &self,
        status: Status,
        category: LogCategory,
        message: impl FnOnce() -> String,
    ) {
        if self.enabled(category) {
            if let Some(sink) = &self.sink {
                let mut text = self.prefix.clone();
                text.push_str(&message());
                sink.log(status, category.name(), &text);
            }
        }
    }

    /// `fmi2SetDebugLogging`: no categories = all; else exactly the named ones are switched.
    /// An unknown (or NULL) name rejects the whole call and switches nothing.
    pub(crate) fn set(&mut self, logging_on: bool, names: &[Option<&str>]) -> Result<(), String> {
        if names.is_empty() {
            for (category, _) in self.categories {
                self.enabled[*category as usize] = logging_on;
            }
            return Ok(());
        }
        let mut indices = Vec::with_capacity(names.len());
        for (k, name) in names.iter().enumerate() {
            let Some(name) = name else {
                return Err(format!("categories[{k}] is NULL"));
            };
            match LogCategory::from_name(name).filter(|c| self.declares(*c)) {
                Some(category) => indices.push(category as usize),
                None => {
                    return Err(format!(
                        "unknown log category \"{name}\" (categories[{k}]); this FMU declares: {}",
                        self.declared()
                    ))
                }
            }
        }
        for i in indices {
            self.enabled[i] = logging_on;
        }
        Ok(())
    }

    fn declared(&self) -> String {
        let names: Vec<&str> = self.categories.iter().map(|(c, _)| c.name()).collect();
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    use LogCategory::{Calls, Events, StatusError, StatusWarning};

    const CATS: &[(LogCategory, &str)] = &[
        (StatusError, ""),
        (StatusWarning, ""),
        (Events, ""),
        (Calls, ""),
    ];

    fn logger(on: bool) -> (Logger, Arc<Mutex<Vec<String>>>) {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let s = seen.clone();
        let sink = move |_: Status, cat: &str, msg: &str| {
            s.lock().unwrap().push(format!("{cat}: {msg}"));
        };
        (Logger::new(Some(Box::new(sink)), "inst", CATS, on), seen)
    }

    #[test]
    fn errors_are_on_by_default_and_debug_categories_follow_logging_on() {
        let (l, _) = logger(false);
        assert!(l.enabled(StatusError));
        assert!(!l.enabled(Events));
        assert!(!l.enabled(Calls));
        let (l, _) = logger(true);
        assert!(l.enabled(Events) && l.enabled(Calls) && l.enabled(StatusWarning));
    }

    #[test]
    fn message_is_not_formatted_when_category_is_off() {
        let (l, seen) = logger(false);
        let mut formatted = false;
        l.log(Status::Ok, Calls, || {
            formatted = true;
            "x".into()
        });
        assert!(!formatted);
        assert!(seen.lock().unwrap().is_empty());
        l.log(Status::Error, StatusError, || "bad".into());
        assert_eq!(
            *seen.lock().unwrap(),
            vec!["logStatusError: inst: bad".to_string()]
        );
    }

    #[test]
    fn set_debug_logging_semantics() {
        let (mut l, _) = logger(false);
        l.set(true, &[]).unwrap();
        assert!(CATS.iter().all(|(c, _)| l.enabled(*c)));
        l.set(false, &[Some(Calls.name())]).unwrap();
        assert!(!l.enabled(Calls) && l.enabled(Events));
        // unknown category: error, nothing switched
        let err = l
            .set(false, &[Some(Events.name()), Some("logNope")])
            .unwrap_err();
        assert!(
            err.contains("logNope") && err.contains(Events.name()),
            "{err}"
        );
        assert!(l.enabled(Events));
        assert!(l.set(true, &[None]).is_err());
        l.set(false, &[]).unwrap();
        assert!(CATS.iter().all(|(c, _)| !l.enabled(*c)));
    }

    #[test]
    fn no_sink_means_nothing_enabled() {
        let l = Logger::new(None, "inst", CATS, true);
        assert!(!l.enabled(StatusError));
    }
}
