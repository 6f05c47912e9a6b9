# Sourced by scripts/install.sh and scripts/debian_base.sh.
# debian_archive_uri CODENAME: the URI of the Debian archive this machine's apt already uses for
# its main suite, or nothing (deb822 .sources first, then one-line .list), so that nothing here names a host.
debian_archive_uri() {
  local codename=$1
  {
    grep -hs -A0 '^URIs:' /etc/apt/sources.list.d/*.sources /dev/null |
      sed -E 's/^URIs:[[:space:]]*//' | tr ' ' '\n'
    grep -hsE "^deb[[:space:]].*[[:space:]]${codename}[[:space:]]" /etc/apt/sources.list \
      /etc/apt/sources.list.d/*.list /dev/null | sed -E 's/^deb[[:space:]]+(\[[^]]*\][[:space:]]+)?([^[:space:]]+).*/\2/'
    true  # a sources file that does not exist is no error
  } | grep -v -e security -e '^$' | grep -i debian | head -n 1
  true
}
