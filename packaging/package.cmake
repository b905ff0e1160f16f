# The firmware's .deb (CPack; the arm64 one is the aarch64-package preset, docs/cross-build.md),
# with what dh_installsystemd, dh_installsysusers and dh_installudev would add in Debian 12:
# the unit, the udev rule and the sysusers file under /usr/lib, the configuration
# as a conffile, the documentation with a copyright file and a changelog, stripped
# binaries, and debhelper-style maintainer scripts (deb-systemd-helper, deb-systemd-invoke)
# that also work for an installation into another root (DPKG_ROOT). Checked by
# scripts/package-test.sh (contents, lintian, install and purge in a scratch root).
set(AM_DOC_DIR ${CMAKE_INSTALL_DATADIR}/doc/avatar-mirror)
install(FILES config/avatar-mirror.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/avatar-mirror)
# The firmware reads the shipped avatars prepared (avatars/*.bin); their .glb sources stay in
# the repository.
install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/avatar-mirror
        PATTERN "*.md" EXCLUDE PATTERN "CMakeLists.txt" EXCLUDE PATTERN "*.glb" EXCLUDE)
# Under /usr/lib, where the first package put them (lintian accepts it): moving a file
# between /lib and /usr/lib from one version to the next deletes it on a merged-/usr
# system such as Raspberry Pi OS (dpkg removes the old path, the same file).
install(FILES systemd/avatar-mirror.service DESTINATION lib/systemd/system)
install(FILES systemd/60-avatar-mirror.rules DESTINATION lib/udev/rules.d)
install(FILES systemd/avatar-mirror.sysusers DESTINATION lib/sysusers.d
        RENAME avatar-mirror.conf)
# The unit's Documentation= and Debian's copyright and (native package) changelog.
execute_process(COMMAND gzip -9nc ${PROJECT_SOURCE_DIR}/packaging/changelog
                OUTPUT_FILE ${PROJECT_BINARY_DIR}/changelog.gz)
install(FILES README.md packaging/copyright ${PROJECT_BINARY_DIR}/changelog.gz
        DESTINATION ${AM_DOC_DIR})
install(FILES packaging/lintian-overrides DESTINATION ${CMAKE_INSTALL_DATADIR}/lintian/overrides
        RENAME avatar-mirror)

set(CPACK_GENERATOR DEB)
# A placeholder address in a reserved domain: lintian needs one; replace it with the
# maintainers' before publishing the package.
set(CPACK_PACKAGE_CONTACT "avatar-mirror developers <avatar-mirror@example.org>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
# The extended description, after the summary line (the project's DESCRIPTION).
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "A camera films a visitor and a 3D avatar on the attached screen follows the
visitor's head and copies their facial expression in real time. One process,
started by systemd as the avatar-mirror user, drawing straight to the display
through DRM/KMS; a GPIO button re-initialises the face template.")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The package makes the service user (systemd-sysusers) and enables the unit itself.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, init-system-helpers (>= 1.52)")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/conffiles ${PROJECT_SOURCE_DIR}/packaging/postinst
    ${PROJECT_SOURCE_DIR}/packaging/prerm ${PROJECT_SOURCE_DIR}/packaging/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
