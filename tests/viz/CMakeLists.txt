find_package(ZLIB REQUIRED)

foreach(test canvas_test font_test palette_test erp_overlay_test bev_test gate_map_test viz_test)
  sphereocc_add_test(${test} ${test}.cpp)
  target_link_libraries(viz_${test} PRIVATE ZLIB::ZLIB)
endforeach()
