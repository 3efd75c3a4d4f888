; expect: 2:10 expected `domain` or `problem`, found `domian`
(define (domian blocks)
  (:predicates (clear ?x)))
