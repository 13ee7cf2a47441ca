//! Generic runtime evaluator.
