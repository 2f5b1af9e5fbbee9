foreach(unit file_util obj pc2 mdd draco_frames ply ply_reader read_any)
  gallop_add_test(${unit}_test SOURCES ${unit}_test.cc LIBS gallop_io)
endforeach()
gallop_add_test(draco_frame_decoder_test SOURCES draco_frame_decoder_test.cc LIBS gallop_io)
