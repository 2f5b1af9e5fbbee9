# client/viewer/: the match viewer page (`--html-out DIR`). Its HTML and JavaScript, and three.js
# bundled by esbuild into one classic script, are embedded into the gallop binary, which writes
# them out with the data; so the page needs no network, no server and no installed data file.
#
# The npm packages are the exact versions of package-lock.json, installed by `npm ci` into this
# build folder (deploy/install-deps.sh installs Node.js and npm).
find_program(GALLOP_NPM npm)
find_program(GALLOP_NODE node)
if(NOT GALLOP_NPM OR NOT GALLOP_NODE)
  message(FATAL_ERROR "npm and node not found: the match viewer bundles three.js with them "
                      "(deploy/install-deps.sh installs them)")
endif()

set(viewer_build ${CMAKE_CURRENT_BINARY_DIR})
set(npm_stamp ${viewer_build}/npm-ci.stamp)
add_custom_command(OUTPUT ${npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${viewer_build}
  # --ignore-scripts: esbuild's binary comes in its platform package; nothing needs to run.
  COMMAND ${GALLOP_NPM} ci --ignore-scripts --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${npm_stamp}
  WORKING_DIRECTORY ${viewer_build}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci (three.js, esbuild, playwright-core) for the match viewer"
  VERBATIM)

# The entry is copied next to node_modules so that esbuild resolves `three` there.
set(three_bundle ${viewer_build}/three.js)
add_custom_command(OUTPUT ${three_bundle}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/three_entry.js
          ${viewer_build}/three_entry.js
  COMMAND ${viewer_build}/node_modules/.bin/esbuild three_entry.js --bundle --format=iife
          --global-name=THREE --minify --legal-comments=inline --log-level=warning
          --outfile=${three_bundle}
  WORKING_DIRECTORY ${viewer_build}
  DEPENDS ${npm_stamp} ${CMAKE_CURRENT_SOURCE_DIR}/three_entry.js
  COMMENT "Bundling three.js for the match viewer"
  VERBATIM)

set(assets_cc ${viewer_build}/viewer_assets.cc)
set(html ${CMAKE_CURRENT_SOURCE_DIR}/match_viewer.html)
set(js ${CMAKE_CURRENT_SOURCE_DIR}/match_viewer.js)
add_custom_command(OUTPUT ${assets_cc}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${assets_cc} -DHEADER=client/viewer/viewer_assets.h
          -DNAMESPACE=gallop::client
          "-DENTRIES=kMatchViewerHtml=${html}|kMatchViewerJs=${js}|kThreeJs=${three_bundle}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${html} ${js} ${three_bundle} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the match viewer page"
  VERBATIM)

add_library(gallop_viewer_assets STATIC ${assets_cc})
target_include_directories(gallop_viewer_assets PUBLIC ${PROJECT_SOURCE_DIR})

# node_modules for the page test (tests/client/match_viewer_page_test.mjs: playwright-core).
set(GALLOP_VIEWER_NODE_MODULES ${viewer_build}/node_modules CACHE INTERNAL "")
