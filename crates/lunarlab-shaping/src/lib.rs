//! Being written: see the API in the tabular/deep prompts.
