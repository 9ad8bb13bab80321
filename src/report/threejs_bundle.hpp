// three.js for the watchable review page's 3D panel, compiled into promanim: the ES module files
// gzip-compressed, each with the module specifiers it imports. Generated at build time by
// src/report/embed_threejs.cmake from the repository's node_modules/three (package-lock.json); a
// build configured without node_modules has none, and the page says its 3D panel is unavailable.
#pragma once

#include <array>
#include <cstddef>

namespace promanim::report_assets {

struct ModuleImport {
    const char* specifier = nullptr;  // as written in the file: "three", "./three.core.js"
    int module = -1;                  // the embedded file it names (an earlier entry)
};

struct EmbeddedModule {
    const char* name;                 // "GLTFLoader.js"
    const unsigned char* gzip;        // the file, gzip-compressed
    std::size_t gzip_size;
    std::array<ModuleImport, 4> imports;  // unused entries have no specifier
};

struct ThreeBundle {
    const char* version;  // three's package.json version, e.g. "0.187.0"
    const EmbeddedModule* modules;
    std::size_t count;    // the page imports three.module.js, GLTFLoader.js and OrbitControls.js by name
};

// nullptr when promanim was built without node_modules/three.
const ThreeBundle* three_bundle();

}  // namespace promanim::report_assets
