//! gripline-bevy
