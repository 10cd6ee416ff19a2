//! gripline-cli
