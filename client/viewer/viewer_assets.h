// The files of the match viewer page, embedded into the binary at build time
// (client/viewer/CMakeLists.txt): written out as they are by WriteMatchViewer().
#ifndef GALLOP_CLIENT_VIEWER_VIEWER_ASSETS_H_
#define GALLOP_CLIENT_VIEWER_VIEWER_ASSETS_H_

#include <string_view>

namespace gallop::client {

// client/viewer/match_viewer.html (index.html of the folder written).
extern const std::string_view kMatchViewerHtml;
// client/viewer/match_viewer.js.
extern const std::string_view kMatchViewerJs;
// three.js (the version of client/viewer/package-lock.json) as one minified classic script
// defining the global THREE, with its licence comment.
extern const std::string_view kThreeJs;

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_VIEWER_VIEWER_ASSETS_H_
