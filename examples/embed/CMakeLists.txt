sphereocc_add_example(embed_sphereocc SOURCE embed_sphereocc.cpp CHECK embed_sphereocc_check.py LIBRARIES ZLIB::ZLIB)
