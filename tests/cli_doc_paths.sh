#!/usr/bin/env bash
# cli_doc_paths.sh -- every repository path that README.md and docs/*.md name
# exists: each word in backticks or in a fenced code block that starts with a
# top-level source folder (cli/, plugin/, tests/, include/, examples/, docs/,
# bench/, tools/, hydraulics/, mechanics/, thermal/, fuzz/, cmake/), and each
# markdown link target (relative to the page; URLs and #anchors skipped).
# Not checked: build trees (build/..., build-*/...: not under those folders),
# globs (a '*'), and placeholders (an all-capitals name such as TARGET/ or
# T.yaml, or NN in testNN.yaml).
# usage: cli_doc_paths.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
src=$(realpath "$2")
cd "$src" || exit 1
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT

# prints "PAGE<TAB>PATH", PATH relative to the source tree
perl -e '
  use strict; use warnings;
  my $top = qr{(?:cli|plugin|tests|include|examples|docs|bench|tools|hydraulics|mechanics|thermal|fuzz|cmake)};
  for my $f (@ARGV) {
    open(my $h, "<", $f) or die "$f: $!\n";
    my $t = do { local $/; <$h> };
    close $h;
    (my $dir = $f) =~ s{[^/]*$}{};
    my %seen;
    my $out = sub { my ($p) = @_; print "$f\t$p\n" unless $seen{$p}++; };
    my $skip = sub {
      my ($p) = @_;
      return 1 if $p =~ /\*/ || $p =~ /NN/;
      (my $base = $p) =~ s{/$}{};
      $base =~ s{.*/}{};
      return $base =~ /^[A-Z][A-Z_]*(\.[a-z0-9]+)?$/;
    };
    while ($t =~ /\]\(([^)\s]+)\)/g) {
      my $p = $1;
      next if $p =~ m{^[A-Za-z][A-Za-z0-9+.-]*:} || $p =~ /^#/;
      $p =~ s/#.*//;
      next if $p eq "" || $skip->($p);
      $p = "$dir$p";
      1 while $p =~ s{(^|/)(?!\.\./)[^/]+/\.\./}{$1};
      $out->($p);
    }
    my @code;
    while ($t =~ /```[^\n]*\n(.*?)```/sg) { push @code, $1 }
    (my $prose = $t) =~ s/```.*?```//sg;
    while ($prose =~ /`([^`]+)`/g) { push @code, $1 }
    for my $c (@code) {
      for my $w (split /[\s=:,;()"\x27\[\]<>|]+/, $c) {
        $w =~ s{^\./}{};
        $w =~ s/[.,;:]+$//;
        next unless $w =~ m{^$top/[A-Za-z0-9_.+/-]*$};
        next if $skip->($w);
        $out->($w);
      }
    }
  }
' README.md docs/*.md >"$tmp" || { echo "FAIL: could not read the pages"; exit 1; }

passed=0
failed=0
while IFS=$'\t' read -r page path; do
  if [ -e "$path" ]; then
    passed=$((passed + 1))
  else
    echo "FAIL: $page names $path, which does not exist"
    failed=$((failed + 1))
  fi
done <"$tmp"
[ "$passed" -gt 50 ] || { echo "FAIL: only $passed paths found: the extraction is broken"; failed=$((failed + 1)); }
echo "cli_doc_paths: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
