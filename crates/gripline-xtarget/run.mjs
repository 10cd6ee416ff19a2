// The wasm32 side of the cross-target check: instantiates the bare module (no imports expected;
// any it has are stubs that throw) and prints the digests in the native side's JSON form.
import { readFileSync } from "node:fs";

const bytes = readFileSync(process.argv[2]);
const module = new WebAssembly.Module(bytes);
const imports = {};
for (const imp of WebAssembly.Module.imports(module)) {
  imports[imp.module] ??= {};
  imports[imp.module][imp.name] = () => {
    throw new Error(`the check called an import: ${imp.module}.${imp.name}`);
  };
}
const { exports } = new WebAssembly.Instance(module, imports);
const hex = (v) => "0x" + BigInt.asUintN(64, v).toString(16).padStart(16, "0");
console.log(
  JSON.stringify({
    core_reference_hash: hex(exports.core_reference_hash()),
    core_state_digest: hex(exports.core_state_digest()),
    world_digest: hex(exports.world_digest()),
  }).replaceAll(",", ", ").replaceAll(":", ": "),
);
