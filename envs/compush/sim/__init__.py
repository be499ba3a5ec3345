"""The typed facade over the Rust core: scenarios, the low-level simulator, the limit surface, argument checks."""
