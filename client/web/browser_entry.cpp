// The WebAssembly module's entry: nothing runs at load; the page calls the functions of
// browser_exports.cpp.
int main() { return 0; }
