// placeholder until the WebAssembly face lands
