//! gripline-rapier
