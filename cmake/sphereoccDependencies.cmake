# Finds sphereocc's dependencies; used by the build and by the installed
# package config alike.
#
# Debian bookworm's xsimd 8.1 package config links its target to a target
# named `xtl` that it never defines (xsimd 8 needs xtl only for xtl::xcomplex
# support, which sphereocc does not use); without a fix the linker looks for a
# libxtl that does not exist. The link is dropped when no xtl target is known.
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(xsimd 8.1)
find_dependency(Threads)
find_dependency(ZLIB)  # io: .npz members and PNG

if(TARGET xsimd AND NOT TARGET xtl)
  get_target_property(_sphereocc_xsimd_links xsimd INTERFACE_LINK_LIBRARIES)
  if(_sphereocc_xsimd_links)
    list(REMOVE_ITEM _sphereocc_xsimd_links xtl)
    set_property(TARGET xsimd PROPERTY INTERFACE_LINK_LIBRARIES "${_sphereocc_xsimd_links}")
  endif()
  unset(_sphereocc_xsimd_links)
endif()
