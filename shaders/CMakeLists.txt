# Shaders are compiled to SPIR-V at build time and embedded (see engine/). Filled in by the engine.
