#!/usr/bin/env python3
"""Lists the C++ functions whose bodies are longer than a limit.

Usage: tools/function_lengths.py [--max N] [--top K] DIR...

A function is counted from the line of its opening brace to the line of its
closing brace, lambdas inside it included. Comments, string literals and raw
strings are blanked first; the heuristics (a brace after `)`, `const`,
`override`, `noexcept` or a trailing return type, not after if/for/while/
switch/catch, outside another function) fit this code base. With --max the
exit status is 1 when any function is longer (the `CodeShape` test runs it
that way); --top lists the K longest.
"""
import argparse
import pathlib
import re
import sys

KEYWORD = re.compile(r'^\s*(if|for|while|switch|catch|do|else|try|namespace|struct|class|enum|union|extern)\b')
SIGNATURE_END = re.compile(r'\)\s*(const)?\s*(noexcept)?\s*(override|final)?\s*(->\s*[\w:<>, *&]+)?\s*$')


def digit_separator(src, i):
    """Whether the ' at src[i] separates digits (1'000) rather than opening a character literal."""
    return src[i] == "'" and 0 < i < len(src) - 1 and src[i - 1].isdigit() and src[i + 1].isdigit()


def blank(src):
    """The source with comments and literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith('//', i):
            j = src.find('\n', i)
            j = n if j < 0 else j
        elif src.startswith('/*', i):
            j = src.find('*/', i + 2)
            j = n if j < 0 else j + 2
        elif src.startswith('R"', i) and (m := re.match(r'R"([^(\s]*)\(', src[i:])):
            j = src.find(')' + m.group(1) + '"', i)
            j = n if j < 0 else j + len(m.group(1)) + 2
        elif src[i] in '"\'' and not digit_separator(src, i):
            j = i + 1
            while j < n and src[j] != src[i] and src[j] != '\n':
                j += 2 if src[j] == '\\' else 1
            j += 1
        else:
            out.append(src[i])
            i += 1
            continue
        out.append(re.sub(r'[^\n]', ' ', src[i:j]))
        i = j
    return ''.join(out)


def functions(path):
    """(lines, first line, signature) of every function defined at namespace or class scope."""
    text = blank(path.read_text(encoding='utf-8'))
    stack, start, line, found = [], 0, 1, []
    for i, c in enumerate(text):
        if c == '\n':
            line += 1
        elif c == '{':
            head = text[start:i].strip()
            last = head.split('\n')[-1] if head else ''
            inside = any(kind == 'function' for kind, _, _ in stack)
            is_function = (not inside and SIGNATURE_END.search(head) is not None and not KEYWORD.match(last)
                           and '=' not in last.split('(')[0])
            stack.append(('function' if is_function else 'block', line, ' '.join(last.split())[:90]))
            start = i + 1
        elif c == '}':
            if stack:
                kind, first, signature = stack.pop()
                if kind == 'function':
                    found.append((line - first + 1, first, signature))
            start = i + 1
        elif c == ';':
            start = i + 1
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--max', type=int, help='fail when a function is longer than this many lines')
    parser.add_argument('--top', type=int, default=0, help='list the K longest functions')
    parser.add_argument('dirs', nargs='+')
    args = parser.parse_args()
    rows = []
    for d in args.dirs:
        for p in sorted(pathlib.Path(d).rglob('*')):
            if p.suffix in ('.cpp', '.h') and p.is_file():
                rows += [(n, f'{p}:{first}', sig) for n, first, sig in functions(p)]
    rows.sort(key=lambda r: -r[0])
    for n, where, sig in rows[:args.top]:
        print(f'{n:5d}  {where}  {sig}')
    if args.max is not None:
        over = [r for r in rows if r[0] > args.max]
        for n, where, sig in over:
            print(f'{where}: {sig} is {n} lines (at most {args.max})')
        print(f'{len(over)} of {len(rows)} functions longer than {args.max} lines')
        return 1 if over else 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
