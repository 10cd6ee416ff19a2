//! The native side of the cross-target check: prints the digests as one JSON object.

fn main() {
    println!(
        "{{\"core_reference_hash\": \"{:#018x}\", \"core_state_digest\": \"{:#018x}\", \"world_digest\": \"{:#018x}\"}}",
        gripline_xtarget::core_reference_hash(),
        gripline_xtarget::core_state_digest(),
        gripline_xtarget::world_digest()
    );
}
