// The WebAssembly module's entry: nothing runs at load; the page calls the display engine's
// C interface (client/engine/avspeech_engine.h) through the module's exports.
int main() { return 0; }
